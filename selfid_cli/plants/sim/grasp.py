"""The settled start grasp, computed once per process and reused by every plant built the same.

Settling the start grasp (close each finger until it touches, squeeze, let the hand come to
rest) takes 0.1-0.25 s of MuJoCo steps and is a deterministic function of the compiled model
and the grasp's inputs, so the many cells of a sweep that a worker process runs on one object
and configuration settle the same grasp again and again. ``MEMO`` keeps each settled state
once per process (a sweep's workers are processes of their own: each settles every key once)
and a plant built with the same key copies it (``mj_copyData``: the whole ``mjData``, contacts,
warm start and time included) instead of settling again: bit-identical to settling it afresh
(tests/test_sim_grasp.py).

The key is everything the settled state depends on, with room to spare: MuJoCo's version, the
model's XML (geometry, placement, physics options), the whole sim configuration (profile,
effects, events, servos, grasp, physics), the whole object, the placement and squeeze of this
grasp, and the seed stream they were drawn from when the regrasp effect draws them. A failed
grasp (``GraspLost``) is not kept. ``SELFID_GRASP_CACHE=0`` in the environment turns the memo
off (every plant settles its own grasp), for measuring what it saves (benchmarks/sweep_wall.py).
"""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import json
import os
import threading

import mujoco
import numpy as np

ENV = "SELFID_GRASP_CACHE"


@dataclasses.dataclass(frozen=True)
class Settled:
    """A settled start grasp: the simulation's whole state and the plant's own (the servo
    targets, where backlash left the spools, the last settle's step count). Never handed out:
    plants copy from it."""

    data: mujoco.MjData
    targets: np.ndarray
    spools: np.ndarray | None
    settle_steps: int


def enabled() -> bool:
    return os.environ.get(ENV, "1").strip() != "0"


def grasp_key(xml: str, cfg: object, obj: object, placement: tuple[float, float, float], preload: float,
              seed: np.random.SeedSequence | None) -> str:
    """The memo's key for a grasp: a hash of everything it depends on (see the module docstring).
    ``seed``: the stream the placement and squeeze were drawn from (None: they were not drawn)."""
    parts = {
        "mujoco": mujoco.__version__,
        "xml": xml,
        "config": dataclasses.asdict(cfg),  # type: ignore[call-overload]
        "object": dataclasses.asdict(obj),  # type: ignore[call-overload]
        "placement": [repr(float(x)) for x in placement],
        "preload": repr(float(preload)),
        "seed": None if seed is None else [repr(seed.entropy), list(seed.spawn_key), seed.pool_size],
    }
    text = json.dumps(parts, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


class GraspMemo:
    """Settled grasps by key, the ``size`` most recently used (a process builds a few objects
    and configurations; each entry is some 15 kB)."""

    def __init__(self, size: int = 32):
        self.size = size
        self._entries: collections.OrderedDict[str, Settled] = collections.OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key: str) -> Settled | None:
        with self._lock:
            hit = self._entries.get(key)
            if hit is None:
                self.misses += 1
            else:
                self.hits += 1
                self._entries.move_to_end(key)
            return hit

    def put(self, key: str, settled: Settled) -> None:
        with self._lock:
            self._entries[key] = settled
            self._entries.move_to_end(key)
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()
            self.hits = self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)


MEMO = GraspMemo()
