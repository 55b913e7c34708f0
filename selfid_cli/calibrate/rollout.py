"""Short simulated recordings made the way the reference real-hand data was recorded, for the
calibration to compute the same statistics on.

The reference plans (README of the reference data) hold one action for blocks of steps, each
actuator's increment one of -1.5 ... 1.5 typical steps in halves, and now and then go out and back
(21 steps, then as many back); a fixed 10 Hz loop steps the hand without waiting for it
(``sim.stepping.mode: fixed``). ``plan`` draws such a plan, kept inside a box of targets around
the start grasp so the hand keeps its grasp; ``record`` runs it on a simulated plant and returns
the ``Series`` the statistics read. Everything is seeded.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from selfid_cli.calibrate.series import Series, concat
from selfid_cli.core.plant import GraspWeak, PlantFault
from selfid_cli.plants.sim.config import CONTROLS, SimConfig
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

# the simulated counterparts of the reference data's objects (30 mm cylinder, 20 mm square
# prism, 40 x 20 mm ellipse): the shipped objects closest in shape
OBJECTS = ("pill_bottle", "orange_cube", "apple")
MEAN_BLOCK = 16.0      # held blocks: geometric, mean 16 (the reference's: quartiles 3-4.5, 11-12, 21-23 steps)
OUT_BACK = 0.5         # share of blocks that go out and back (the reference's out-and-back legs: mostly 21 steps)
LEG = 21               # ... each leg this many steps
LEVELS = (-1.0, -0.5, 0.0, 0.5, 1.0)  # each actuator's increment, typical steps (the reference's, but +-1.5)
DIRECTIONS = np.array([(a, b) for a in LEVELS for b in LEVELS if (a, b) != (0.0, 0.0)])


@dataclasses.dataclass(frozen=True)
class Recording:
    """How the calibration records the simulated hand."""

    step_units: float = 0.75   # one typical step, action units (about 0.2 mm of motion: the reference's 0.18)
    steps: int = 300           # per object
    box_units: float = 12.0    # the targets stay within this of the start grasp's, each actuator
    objects: tuple[str, ...] = OBJECTS
    seed: int = 0
    # 'reference': plans like the reference data's, under its fixed 10 Hz stepping; 'characterize':
    # the script of `selfid hardware characterize` in action units (step_units 1), stepped as the
    # configuration says (a user's hand, recorded by selfid's hardware backend)
    script: str = "reference"


def plan(rng: np.random.Generator, steps: int, box: float) -> np.ndarray:
    """(steps, 2) controls in typical steps: held blocks of a direction of DIRECTIONS, of geometric
    lengths of mean MEAN_BLOCK, or (a share OUT_BACK) out and back, LEG steps each way; a block
    that would leave the box [-box, box]^2 of summed controls (typical steps) is turned around,
    and ends early if it would leave it still."""
    out: list[np.ndarray] = []
    pos = np.zeros(2)
    while len(out) < steps:
        d = DIRECTIONS[rng.integers(len(DIRECTIONS))]
        back = rng.random() < OUT_BACK
        n = LEG if back else int(rng.geometric(1.0 / MEAN_BLOCK))
        if np.any(np.abs(pos + n * d) > box):
            d = -d
        m = 0  # the steps of the block that stay in the box (a block at the edge ends early)
        while m < n and np.all(np.abs(pos + d) <= box + 1e-9):
            out.append(d)
            pos = pos + d
            m += 1
        for _ in range(m if back else 0):
            out.append(-d)
            pos = pos - d
    return np.array(out[:steps])


# the reference data's objects and the simulated objects their plans are replayed on (``plans``)
REPLAY_OBJECTS = {"cyl30": "pill_bottle", "sqr": "orange_cube", "ellipse": "apple"}
END_DROP = 10          # a replayed episode that ends lost or stopped loses its last steps, as the data's do


def _episode(cfg: SimConfig, obj: str, v: np.ndarray, step_units: float, seed: np.random.SeedSequence,
             session_seed: int) -> Series:
    """The controls v (typical steps) run on a new plant holding ``obj``: one episode, ending
    'lost' (the grasp lost) or 'stopped' (a weak grasp stops before the loss, as selfid's runs do)
    at a fault."""
    plant = SimPlant(cfg, load_object(obj), seed=seed, session_seed=session_seed)
    z = [plant.observe().z[:2]]
    end = "ok"
    for u in v * step_units:
        try:
            z.append(plant.execute(u).z[:2])
        except PlantFault as exc:
            end = "stopped" if isinstance(exc, GraspWeak) else "lost"
            break
    n = len(z) - 1
    t = np.arange(n) * cfg.stepping.period_ms / 1000.0 if cfg.stepping.mode == "fixed" else None
    return Series.from_path(v[:n] * step_units, np.array(z), t=t, ends={0: end}, name=obj)


def record(cfg: SimConfig, rec: Recording, name: str = "sim",
           plans: dict[str, list[np.ndarray]] | None = None) -> Series:
    """The plan run on each object under ``cfg`` (see ``Recording.script``); one episode per
    object. An episode that loses its grasp ends there ('lost').

    ``plans``: {simulated object: [controls (n, 2) in typical steps, one array an episode]}
    replayed instead (e.g. the reference data's own, ``readers.reference_plans``), each episode on
    a new plant under the reference's fixed 10 Hz stepping, its steps ``rec.step_units`` each; an
    episode that ends lost or stopped loses its last END_DROP steps, as the reader trims the
    data's (``rec.steps`` and ``rec.objects`` are not used)."""
    from selfid_cli.calibrate.characterize import script

    if rec.script == "reference" or plans is not None:
        cfg = dataclasses.replace(cfg, stepping=dataclasses.replace(cfg.stepping, mode="fixed"))
    parts = []
    if plans is not None:
        for i, (obj, episodes) in enumerate(plans.items()):
            seeds = np.random.SeedSequence([rec.seed, i]).spawn(len(episodes))
            for v, ss in zip(episodes, seeds, strict=True):
                s = _episode(cfg, obj, np.asarray(v, float), rec.step_units, ss, rec.seed)
                if s.ends[0] != "ok":  # one step is kept, so a loss within END_DROP steps still counts
                    keep = max(len(s.u) - END_DROP, min(len(s.u), 1))
                    s = Series(s.u[:keep], s.z0[:keep], s.z1[:keep],
                               t=None if s.t is None else s.t[:keep], ends=s.ends, name=obj)
                parts.append(s)
        return concat(parts, name=name)
    seeds = np.random.SeedSequence(rec.seed).spawn(len(rec.objects))
    for obj, ss in zip(rec.objects, seeds, strict=True):
        plan_ss, plant_ss = ss.spawn(2)
        v = (plan(np.random.default_rng(plan_ss), rec.steps, rec.box_units / rec.step_units) if rec.script == "reference"
             else np.array([st.u for st in script(CONTROLS)]))
        parts.append(_episode(cfg, obj, v, rec.step_units, plant_ss, rec.seed))
    return concat(parts, name=name)
