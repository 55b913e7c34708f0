"""Fit the simulated hand's effect magnitudes to a real hand's statistics (`selfid calibrate`).

Each magnitude is bounded within a physically plausible range, stated with its source
(``PARAMETERS``; docs/sim.md, "Calibration"). The fit is cheap and deterministic: every
evaluation records the same seeded plans (``rollout.record``: a few hundred steps on three
objects, under the reference data's fixed 10 Hz stepping) and compares the statistics of
``stats.hand_stats`` with the targets:

1. the scales, each set from one statistic it governs almost alone, by a proportional update
   (twice): the typical step (``response_mm``), the sensing noise (``noise_mm``), the slip rate
   (``jump_pct``);
2. the dynamics -- the friction's growth with tension, the servos' latency and lag -- against the
   reversal and return statistics (``FITTED``), by Nelder-Mead in the unit cube of their ranges
   (a few dozen evaluations);
3. the noise and the slip rate once more (the typical step stays: the dynamics were fitted with
   it), and a final evaluation whose residuals the profile file records.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from selfid_cli.calibrate.rollout import Recording, record
from selfid_cli.calibrate.stats import hand_stats
from selfid_cli.plants.sim.config import SimConfig


@dataclasses.dataclass(frozen=True)
class Parameter:
    path: str            # where in the sim settings (dotted), or 'step_units' (the recording's)
    low: float
    high: float
    source: str


PARAMETERS: dict[str, Parameter] = {
    "step_units": Parameter("step_units", 0.2, 2.0, "the typical step's size in action units: a unit choice, not an effect"),
    "white_mm": Parameter("effects.sensing.white_mm", 0.0, 0.1,
                          "tracking noise at rest 0.02-0.04 mm (the reference data); a webcam tag tracker 0.01-0.1 mm"),
    "slip_per_step": Parameter("effects.stick_slip.slip_per_step", 0.0, 0.02,
                               "slips on 0.05-0.5 % of steps (the reference data's jumps over 1 mm); up to 2 % allowed"),
    "latency_ms": Parameter("stepping.latency_ms", 0.0, 110.0,
                            "bus round trip of a sync write and read at 57600 baud (10-30 ms) plus up to one loop period"),
    "servo_tau_ms": Parameter("stepping.servo_tau_ms", 10.0, 300.0,
                              "a Dynamixel position loop's response under tendon load: tens to a few hundred ms"),
    "tension_fraction": Parameter("effects.tension_friction.tension_fraction", 0.0, 0.1,
                                  "capstan e^(mu theta) - 1 with mu 0.05-0.15 (Dyneema on steel) over 1-2 rad of wrap, lumped"),
}
SCALES = {"step_units": "response_mm", "white_mm": "noise_mm", "slip_per_step": "jump_pct"}
SERVO = ("latency_ms", "servo_tau_ms")  # the servos' response
DYNAMICS = ("tension_fraction", *SERVO)
# the statistics the dynamics are fitted to, each with its weight
FITTED = {"continuation": 1.0, "steps_to_reverse": 0.5, "travel_to_reverse": 0.5, "motion_lost": 1.0, "return_ratio": 1.0}
REPORTED = ("noise_mm", "response_mm", "gain_cv", "continuation", "steps_to_reverse", "motion_lost",
            "return_ratio", "slip_pct", "jump_pct", "predict_k30", "grasp_loss_per_100")


def get(cfg: SimConfig, path: str) -> float:
    obj: Any = cfg
    for part in path.split("."):
        obj = getattr(obj, part)
    return float(obj)


def put(cfg: Any, path: str, value: float) -> Any:
    """``cfg`` with the dotted field ``path`` replaced (nested frozen dataclasses)."""
    head, _, rest = path.partition(".")
    if not rest:
        return dataclasses.replace(cfg, **{head: value})
    return dataclasses.replace(cfg, **{head: put(getattr(cfg, head), rest, value)})


def start_config(cfg: SimConfig) -> SimConfig:
    """The hardware profile with the fitted effects switched on (creep as the config says)."""
    cfg = dataclasses.replace(cfg, profile="hardware")
    for name in ("sensing", "stick_slip", "tension_friction", "friction"):
        cfg = put(cfg, f"effects.{name}.enabled", True)
    return cfg


def residual(sim: float, real: float) -> float:
    """(sim - real) / half the real value's size (floor 0.05): 1 is off by half the real value."""
    if not (math.isfinite(sim) and math.isfinite(real)):
        return 3.0
    return (sim - real) / max(0.5 * abs(real), 0.05)


@dataclasses.dataclass
class Fit:
    values: dict[str, float]
    stats: dict[str, float]
    targets: dict[str, float]
    evaluations: int
    config: SimConfig


def calibrate(cfg: SimConfig, targets: dict[str, float], rec: Recording = Recording(), fit: tuple[str, ...] = DYNAMICS,
              max_evals: int = 40, progress: Callable[[str], None] = lambda _m: None,
              scales: tuple[str, ...] = tuple(SCALES)) -> Fit:
    """Fit ``fit`` (names of DYNAMICS) and ``scales`` (names of SCALES) to ``targets``
    ({statistic: value})."""
    from scipy.optimize import minimize

    base = start_config(cfg)
    values = {k: (rec.step_units if k == "step_units" else get(base, p.path)) for k, p in PARAMETERS.items()
              if k in fit or k in scales}
    count = [0]

    def evaluate(vals: dict[str, float]) -> dict[str, float]:
        c = base
        for k, v in vals.items():
            if k != "step_units":
                c = put(c, PARAMETERS[k].path, v)
        count[0] += 1
        return hand_stats(record(c, dataclasses.replace(rec, step_units=vals.get("step_units", rec.step_units))))

    def clip(k: str, v: float) -> float:
        return float(np.clip(v, PARAMETERS[k].low, PARAMETERS[k].high))

    def rescale(stats: dict[str, float], keys: tuple[str, ...] = scales) -> None:
        for k in (k for k in keys if k in scales):
            stat = SCALES[k]
            sim, real = stats.get(stat, math.nan), targets.get(stat, math.nan)
            if not (math.isfinite(sim) and math.isfinite(real)):
                continue
            if k == "white_mm":  # noise adds in quadrature to what the camera and motion leave
                rest = max(sim**2 - values[k] ** 2, 0.0)
                values[k] = clip(k, math.sqrt(max(real**2 - rest, 0.0)))
            elif sim > 0:
                values[k] = clip(k, values[k] * real / sim)
            elif k == "slip_per_step" and real > 0:
                values[k] = clip(k, max(values[k], 1e-3) * 2.0)

    for _ in range(2):
        rescale(evaluate(values))
    names = [k for k in DYNAMICS if k in fit]
    lo = np.array([PARAMETERS[k].low for k in names])
    span = np.array([PARAMETERS[k].high - PARAMETERS[k].low for k in names])

    def objective(x: np.ndarray) -> float:
        vals = dict(values, **{k: clip(k, lo[i] + span[i] * x[i]) for i, k in enumerate(names)})
        stats = evaluate(vals)
        cost = sum(w * residual(stats.get(s, math.nan), targets[s]) ** 2 for s, w in FITTED.items() if s in targets)
        progress(f"evaluation {count[0]}: cost {cost:.3f} at " + ", ".join(f"{k} {vals[k]:.3g}" for k in names))
        return cost

    if names:
        x0 = np.clip((np.array([values[k] for k in names]) - lo) / span, 0.05, 0.95)
        res = minimize(objective, x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(names),
                       options={"maxfev": max_evals, "xatol": 0.02, "fatol": 1e-3, "initial_simplex": _simplex(x0)})
        values.update({k: clip(k, lo[i] + span[i] * res.x[i]) for i, k in enumerate(names)})
    rescale(evaluate(values), ("white_mm", "slip_per_step"))  # the step stays: the dynamics were fitted with it
    final = evaluate(values)
    out = base
    for k, v in values.items():
        if k != "step_units":
            out = put(out, PARAMETERS[k].path, v)
    return Fit(values, final, targets, count[0], out)


def _simplex(x0: np.ndarray, step: float = 0.25) -> np.ndarray:
    """Nelder-Mead's first simplex: x0 and a quarter of each range along each axis, inward."""
    pts = [x0]
    for i in range(len(x0)):
        p = x0.copy()
        p[i] = p[i] + step if p[i] + step <= 1.0 else p[i] - step
        pts.append(p)
    return np.array(pts)
