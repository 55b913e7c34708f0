"""What a user asks a command to do, as one typed object per command, checked in one place.

The command line builds a request from its options, a script builds it in code
(docs/api.md), a sweep builds one per cell; all three go through the same checks here, when the
request is made, before anything is read or written. What needs files (the session, the
trajectory, the object) is checked next, by ``runs.plan``. A mistake is one ``UserError`` line
naming the option.

Bounds on the command's own numbers (with their reasons):

* ``seed`` in [0, 2**63): numpy's SeedSequence takes any non-negative integer; one that fits a
  signed 64-bit field keeps the manifest's JSON readable by every tool.
* ``initial`` in [0, MAX_INITIAL]: Eq. 4 needs two points to explore (0 on a traced session is
  "use its model"); each action is a plant step and a point of the GPs' O(n^3) fit, and the
  paper uses at most 30 (Sec. VI-B): 10,000 is far past any use and well within memory.
* ``scale`` in (0, MAX_SCALE] and finite: it multiplies the keypoints (mm); the reach guard
  and the waypoint count then bound what is traced.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from selfid_cli.config import run as configmod
from selfid_cli.config.trajectory_file import MODES
from selfid_cli.errors import UserError

ConfigArg = str | configmod.RunConfig | None  # a config file, a built configuration, or neither

MAX_SEED = 2 ** 63 - 1
MAX_INITIAL = 10_000
MAX_SCALE = 1000.0


def _check_common(req: Any) -> None:
    if isinstance(req.seed, bool) or not isinstance(req.seed, int) or not 0 <= req.seed <= MAX_SEED:
        raise UserError(f"--seed must be an integer in [0, {MAX_SEED}], got {req.seed!r}")
    if req.backend is not None:
        from selfid_cli.plants import registry
        if req.backend not in registry.names():
            raise UserError(f"--backend must be one of {', '.join(registry.names())}, got {req.backend!r}")
    if req.variant is not None and req.variant not in configmod.VARIANTS:
        raise UserError(f"--variant must be one of {', '.join(configmod.VARIANTS)}, got {req.variant!r}")
    if not isinstance(req.overrides, Mapping):
        raise UserError(f"overrides must be a mapping of configuration paths to values, got {type(req.overrides).__name__}")


def _check_initial(initial: Any, low: int) -> None:
    if isinstance(initial, bool) or not isinstance(initial, int) or not low <= initial <= MAX_INITIAL:
        why = " (Eq. 4 needs two points)" if low == 2 else ""
        raise UserError(f"--initial must be an integer in [{low}, {MAX_INITIAL}]{why}, got {initial!r}")


def _check_tracing(req: Any) -> None:
    if isinstance(req.scale, bool) or not isinstance(req.scale, int | float) or not math.isfinite(req.scale) \
            or not 0 < req.scale <= MAX_SCALE:
        raise UserError(f"--scale must be a finite number in (0, {MAX_SCALE:g}], got {req.scale!r}")
    if req.mode is not None and req.mode not in MODES:
        raise UserError(f"--mode must be one of {', '.join(MODES)}, got {req.mode!r}")
    if req.controller is not None:
        from selfid_cli.core.controllers import CONTROLLERS
        if req.controller not in CONTROLLERS:
            raise UserError(f"--controller must be one of {', '.join(CONTROLLERS)}, got {req.controller!r}")


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Common:
    """What every run command takes: config, a config file or a built RunConfig (None: the
    session's own, else the defaults); variant and backend (None: the configuration's); seed;
    condition, the sweep condition the run belongs to ('' outside one); overrides,
    configuration paths to values applied over the configuration (``{"algorithm.mpc.sigma":
    0.05}``), as a sweep's axes are (the run records them)."""

    config: ConfigArg = None
    variant: str | None = None
    backend: str | None = None
    seed: int = 0
    condition: str = ""
    overrides: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_common(self)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Tracing(_Common):
    """What the tracing commands take besides: any_backend, use a model learned on another
    backend; force, trace a path that leaves the object's known reachable region; controller,
    what chooses the controls (None: the configuration's); mode, 'path' or 'waypoints' (None: the
    file's); scale, multiplies the keypoints."""

    any_backend: bool = False
    force: bool = False
    controller: str | None = None
    mode: str | None = None
    scale: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_tracing(self)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ExploreRequest(_Common):
    """`selfid explore`: ``initial`` exploratory actions on a new grasp (Alg. 2), then the fit.
    session: the session folder (created if new, else its dataset is extended); object: a
    shipped name or an object file (None: the session's, else the backend's default); apart: on
    an existing session, add none of the run's points to it (another plant profile needs it)."""

    session: str
    object: str | None = None
    initial: int = 20
    apart: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_initial(self.initial, 2)


@dataclasses.dataclass(frozen=True, kw_only=True)
class TraceRequest(_Tracing):
    """`selfid trace`: trace ``trajectory`` with the session's model (Alg. 1, 3). initial:
    exploratory actions when the session has no model yet; create: a missing session is
    created and explored first, all in one run; apart: as ExploreRequest's."""

    trajectory: str
    session: str
    object: str | None = None
    initial: int = 20
    create: bool = False
    apart: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_initial(self.initial, 2 if self.create else 0)


@dataclasses.dataclass(frozen=True, kw_only=True)
class TransferRequest(_Tracing):
    """`selfid transfer`: a new session on ``object`` starting from the dataset and models of the
    ``source`` session (Sec. IV-C), no initial exploration, then a trace of ``trajectory``."""

    source: str
    session: str
    object: str
    trajectory: str


Request = ExploreRequest | TraceRequest | TransferRequest
