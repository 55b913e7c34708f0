"""The hand statistics (issue 22): how a hand responds to its controls, from any record of it.

Pure numpy on a ``Series`` (selfid_cli/calibrate/series.py). Every control is divided by its
data's typical step first (``series.typical_step``), so a hand driven in degrees and one driven
in normalised servo units compare per typical step; positions are mm. ``hand_stats`` returns
them all as one flat ``{name: float}`` (NaN where the record cannot say: no held steps, no
reversals, ...); ``STATISTICS`` names, units and describes each. The exact definitions are the
docstrings below and docs/sim.md, "Hand statistics".

A displacement between two observations carries the noise of both, sqrt(2) sigma per axis: a
step *moves the object* when its displacement exceeds ``motion_threshold`` = 3 sqrt(2) sigma
(pure noise exceeds it on 1.1 % of steps: the norm of 2-D Gaussian noise is Rayleigh).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from selfid_cli.calibrate.predict import predictability
from selfid_cli.calibrate.series import (
    SAME_TOL,
    Series,
    constant_runs,
    held,
    moving,
    normalised,
    robust_std,
    runs,
    typical_step,
)

MIN_REST = 8          # observations at rest needed to measure the noise there
GRID = 3              # the workspace is cut into GRID x GRID cells of equal occupancy
MIN_BIN = 5           # steps a (cell, direction) bin needs for its median gain
SLIP_FACTOR = 5.0     # a slip: a step's motion above this many times its local response (+ noise)
JUMP_MM = 1.0         # a jump: a step's motion above this, mm
LOST_STEPS = 3        # motion lost is counted over this many steps after a reversal
MIN_HOLD = 5          # held steps in a row that measure drift
KS = (10, 20, 30)     # predictability: a GP on the first k actions of each episode
HORIZON = 20          # ... predicting the motion of the next HORIZON steps


@dataclasses.dataclass(frozen=True)
class Stat:
    label: str
    unit: str
    compare: bool = True  # a statistic of the hand (compared in tables), not a count


STATISTICS: dict[str, Stat] = {
    "typical_step": Stat("typical step (control units)", "units", False),
    "steps": Stat("steps", "", False),
    "noise_mm": Stat("position noise per axis", "mm"),
    "noise_x_mm": Stat("position noise, x", "mm", False),
    "noise_y_mm": Stat("position noise, y", "mm", False),
    "response_mm": Stat("response per typical step", "mm"),
    "gain_cv": Stat("local gain's spread across the workspace (robust CV)", ""),
    "step_gain_cv": Stat("per-step gain's spread (robust CV)", ""),
    "continuation": Stat("first step after a reversal: motion along the old direction / old speed", ""),
    "steps_to_reverse": Stat("steps until the object reverses (median)", "steps"),
    "travel_to_reverse": Stat("travel the old way before it reverses (old steps)", "steps"),
    "censored_reversals": Stat("reversals whose new control ended before the object reversed", "fraction", False),
    "motion_lost": Stat(f"motion lost in the first {LOST_STEPS} steps after a reversal (old steps)", "steps"),
    "reversals": Stat("reversals", "", False),
    "return_ratio": Stat("return after an out-and-back: miss / excursion", ""),
    "out_backs": Stat("out-and-back moves", "", False),
    "slip_pct": Stat(f"slips: steps over {SLIP_FACTOR:g}x their local response", "%"),
    "jump_pct": Stat(f"steps with a jump over {JUMP_MM:g} mm", "%"),
    "drift_mm_per_step": Stat("drift under held controls", "mm/step"),
    "drift_mm_per_s": Stat("drift under held controls", "mm/s"),
    "grasp_loss_per_100": Stat("grasp losses per 100 steps", "1/100 steps"),
    "stops_per_100": Stat("stops before a loss (overload, grasp margin, fault) per 100 steps", "1/100 steps"),
    **{f"predict_k{k}": Stat(f"GP on the first {k} actions: share of the next {HORIZON} steps' motion explained", "")
       for k in KS},
    "explore_moving": Stat("exploratory actions that move the object (over the noise floor)", "fraction"),
}

NAN = float("nan")


def motion_threshold(noise_mm: float) -> float:
    """The displacement (mm) over which a step moved the object: 3 sqrt(2) sigma; 0 when the
    noise is not known."""
    return 3.0 * np.sqrt(2.0) * noise_mm if np.isfinite(noise_mm) else 0.0


def held_runs(series: Series, v: np.ndarray) -> list[tuple[int, int]]:
    """The runs [a, b) of at least MIN_HOLD held steps in a row, in one episode."""
    h = held(v)
    same = h[1:] & h[:-1] if len(h) > 1 else np.zeros(0, bool)
    return [(a, b) for a, b in runs(series, same) if h[a] and b - a >= MIN_HOLD]


def _run_positions(series: Series, a: int, b: int) -> np.ndarray:
    """(b - a + 1, 2) the POMs observed around the steps a..b-1: before each, and after the last."""
    return np.vstack([series.z0[a:b], series.z1[b - 1]])


def _line_fit(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(slope per step (2,), residuals (m, 2)) of a least-squares line through m positions."""
    k = np.arange(len(z)) - (len(z) - 1) / 2
    slope = k @ (z - z.mean(axis=0)) / (k @ k)
    return slope, z - z.mean(axis=0) - np.outer(k, slope)


def noise_floor(series: Series, v: np.ndarray | None = None) -> tuple[float, float, str]:
    """(sigma_x, sigma_y, source): the measurement noise per axis, mm.

    At rest: over the runs of at least MIN_HOLD held steps (``held_runs``), the residuals of the
    observed POMs from a least-squares line through each run (so that a steady creep does not
    count), each run's scaled by sqrt(m / (m - 2)) for the line's two parameters; residuals over
    5 robust stds (a slip while held) are left out; sigma = their root mean square per axis. It
    needs MIN_REST observations. Without them, from constant-control steps: the second
    difference of the POM over two steps of one control in one episode, z[i+2] - 2 z[i+1] + z[i],
    carries 6 sigma^2 of noise; sigma = robust_std / sqrt(6). That one is an upper bound: it
    also holds the motion's own change from step to step (the reference data has no held
    steps). ('none', NaN) if neither exists.
    """
    v = normalised(series) if v is None else v
    resid = []
    for a, b in held_runs(series, v):
        z = _run_positions(series, a, b)
        resid.append(_line_fit(z)[1] * np.sqrt(len(z) / (len(z) - 2)))
    if resid and sum(map(len, resid)) >= MIN_REST:
        r = np.vstack(resid)
        keep = np.all(np.abs(r) <= 5 * np.maximum(robust_std(r), 1e-12), axis=1)
        sx, sy = np.sqrt((r[keep] ** 2).mean(axis=0))
        return float(sx), float(sy), "rest"
    dz = series.dz
    if len(series) > 1:
        pair = series.same_episode_as_next() & (np.abs(np.diff(v, axis=0)).max(axis=1) <= SAME_TOL)
        if pair.sum() >= MIN_REST:
            d2 = dz[1:][pair] - dz[:-1][pair]
            sx, sy = robust_std(d2) / np.sqrt(6.0)
            return float(sx), float(sy), "constant-control"
    return NAN, NAN, "none"


def _gains(series: Series, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mask, gain, bin) of the moving steps: gain = |dz| / |v| (mm per typical step), bin = the
    step's (workspace cell, direction class) as one int."""
    mask = moving(v)
    vn = np.linalg.norm(v, axis=1)
    gain = np.where(mask, np.linalg.norm(series.dz, axis=1) / np.where(vn > 0, vn, 1.0), np.nan)
    cells = np.zeros(len(series), int)
    if mask.any():
        for axis in (0, 1):
            edges = np.quantile(series.z0[mask, axis], np.linspace(0, 1, GRID + 1)[1:-1])
            cells = cells * GRID + np.searchsorted(edges, series.z0[:, axis])
    # direction classes: the control's angle in the first two components, to the nearest 45 deg
    ang = np.arctan2(v[:, 1] if v.shape[1] > 1 else np.zeros(len(v)), v[:, 0])
    direction = np.round(ang / (np.pi / 4)).astype(int) % 8
    return mask, gain, cells * 8 + direction


def response(series: Series, v: np.ndarray | None = None) -> dict[str, float]:
    """response_mm: the median over moving steps (largest normalised control >= 0.5) of
    |dz| / |v|, the POM's motion per typical step, mm.

    gain_cv: the local gain's spread across the workspace. The moving steps are binned by where
    they start (a GRID x GRID grid of the POM's quantiles: cells of equal occupancy) and by the
    control's direction (8 classes of 45 deg); a bin with at least MIN_BIN steps has a local
    gain, its median |dz| / |v|. Each local gain is divided by the median of its direction's
    local gains (so directions of different gain compare), and gain_cv = robust_std / median of
    these ratios. NaN with fewer than 3 bins.

    step_gain_cv: robust_std / median of the moving steps' own gains |dz| / |v|, whatever their
    place and direction (what varies from step to step, the noise's share included).
    """
    v = normalised(series) if v is None else v
    mask, gain, bins = _gains(series, v)
    out = {"response_mm": NAN, "gain_cv": NAN, "step_gain_cv": NAN}
    if mask.any():
        med = float(np.median(gain[mask]))
        out.update(response_mm=med, step_gain_cv=float(robust_std(gain[mask]) / med) if med > 0 else NAN)
    ratios = []
    for d in range(8):
        local = [np.median(gain[mask & (bins == b)]) for b in np.unique(bins[mask & (bins % 8 == d)])
                 if (mask & (bins == b)).sum() >= MIN_BIN]
        if local and np.median(local) > 0:
            ratios.extend(np.asarray(local) / np.median(local))
    if len(ratios) >= 3:
        out["gain_cv"] = float(robust_std(np.asarray(ratios)) / np.median(ratios))
    return out


def local_response(series: Series, v: np.ndarray) -> np.ndarray:
    """(N,) each step's expected motion, mm: its bin's median gain (else its direction's, else
    the overall median) times |v|."""
    mask, gain, bins = _gains(series, v)
    overall = np.median(gain[mask]) if mask.any() else 0.0
    expect = np.full(len(series), overall)
    for d in range(8):
        sel = mask & (bins % 8 == d)
        if sel.sum():
            expect[bins % 8 == d] = np.median(gain[sel])
    for b in np.unique(bins[mask]):
        sel = mask & (bins == b)
        if sel.sum() >= MIN_BIN:
            expect[bins == b] = np.median(gain[sel])
    return expect * np.linalg.norm(v, axis=1)


def _cos(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    return float(a @ b / (na * nb)) if na > 0 and nb > 0 else 0.0


def reversals(series: Series, v: np.ndarray, noise_mm: float) -> dict[str, float]:
    """The response to a reversal of the control.

    A reversal is a step i whose control points against the previous step's (cosine < -0.5),
    both moving, in one episode. The old block is the run of steps before i whose controls point
    the way of step i - 1's (cosine > 0.9); the old motion d_old is the mean dz of its last (up to
    3) steps, and it must exceed the motion threshold (else the object was not moving and there
    is nothing to reverse). The new block is the run from i of steps pointing the way of step
    i's control. With c_j = dz[i+j] . d_old / |d_old|^2 (the motion along the old direction,
    in old steps) and r_j = |v[i+j]| / |v[i-1]| (the new control's size in old ones):

    continuation: the median of c_0 (+1: the object keeps going the old way at the old speed;
        -1: it reverses at once; 0: it stops dead). The issue's table writes it with the other
        sign for its ideal-profile value (+0.97, "reverses at once").
    steps_to_reverse: the median of the first j + 1 with c_j <= -0.25 (moving back at a quarter
        of the old speed), over the reversals whose new block gets there; censored_reversals:
        the share whose new block ended first.
    travel_to_reverse: the median of sum_{m < j} c_m over the same reversals (how far, in old
        steps, it went on the old way before reversing).
    motion_lost: over reversals whose new block lasts LOST_STEPS steps, the median of
        sum_{j < LOST_STEPS} (r_j + c_j): the motion the new control should have made, minus
        what it made, in old steps (0: full speed back at once).
    """
    out = {"continuation": NAN, "steps_to_reverse": NAN, "travel_to_reverse": NAN, "censored_reversals": NAN,
           "motion_lost": NAN, "reversals": 0.0}
    if len(series) < 2:
        return out
    mov = moving(v)
    thr = motion_threshold(noise_mm)
    same_ep = series.same_episode_as_next()
    dz = series.dz
    first, steps, travel, lost, censored = [], [], [], [], 0
    for i in range(1, len(series)):
        if not (same_ep[i - 1] and mov[i] and mov[i - 1] and _cos(v[i], v[i - 1]) < -0.5):
            continue
        a = i - 1
        while a > 0 and same_ep[a - 1] and mov[a - 1] and _cos(v[a - 1], v[i - 1]) > 0.9:
            a -= 1
        d_old = dz[max(a, i - 3):i].mean(axis=0)
        speed = float(np.linalg.norm(d_old))
        if speed <= max(thr, 1e-12):
            continue
        b = i + 1
        while b < len(series) and same_ep[b - 1] and mov[b] and _cos(v[b], v[i]) > 0.9:
            b += 1
        c = dz[i:b] @ d_old / speed**2
        r = np.linalg.norm(v[i:b], axis=1) / np.linalg.norm(v[i - 1])
        first.append(c[0])
        back = np.flatnonzero(c <= -0.25)
        if len(back):
            steps.append(back[0] + 1)
            travel.append(c[:back[0]].sum())
        else:
            censored += 1
        if b - i >= LOST_STEPS:
            lost.append(float((r[:LOST_STEPS] + c[:LOST_STEPS]).sum()))
    n = len(first)
    if n:
        out.update(continuation=float(np.median(first)), censored_reversals=censored / n, reversals=float(n))
        if steps:
            out.update(steps_to_reverse=float(np.median(steps)), travel_to_reverse=float(np.median(travel)))
        if lost:
            out["motion_lost"] = float(np.median(lost))
    return out


def return_ratio(series: Series, v: np.ndarray, noise_mm: float) -> dict[str, float]:
    """return_ratio: the median over out-and-back moves of miss / excursion.

    An out-and-back: a run of n steps of one control (the out leg; a maximal run, components
    within SAME_TOL), moving, directly followed in the same episode by at least n steps of its
    opposite (within SAME_TOL of -v); the back leg is the first n of them, so the controls sum
    to zero. excursion = |z after the out leg - z before it|, miss = |z after the back leg - z
    before the out leg|; moves whose excursion is under the motion threshold are left out. The
    miss of an exact return is the difference of two noisy observations (E miss^2 = 4 sigma^2 in
    the plane), so that is taken off: miss = sqrt(max(miss^2 - 4 sigma^2, 0)) (when the noise is
    known). 0: the object comes back exactly; 1: it stays where the out leg took it.
    """
    thr = motion_threshold(noise_mm)
    bias = 4.0 * noise_mm**2 if np.isfinite(noise_mm) else 0.0
    mov = moving(v)
    blocks = constant_runs(series, v)
    ratios = []
    for (a, b), (c, d) in zip(blocks, blocks[1:], strict=False):
        n = b - a
        if c != b or not mov[a] or series.ep[a] != series.ep[c] or d - c < n:
            continue
        if np.abs(v[c] + v[a]).max() > SAME_TOL:
            continue
        excursion = np.linalg.norm(series.z1[b - 1] - series.z0[a])
        if excursion <= max(thr, 1e-12):
            continue
        miss2 = float(np.sum((series.z1[c + n - 1] - series.z0[a]) ** 2)) - bias
        ratios.append(np.sqrt(max(miss2, 0.0)) / excursion)
    return {"return_ratio": float(np.median(ratios)) if ratios else NAN, "out_backs": float(len(ratios))}


def slips(series: Series, v: np.ndarray, noise_mm: float) -> dict[str, float]:
    """slip_pct: the share (%) of moving steps whose motion |dz| exceeds SLIP_FACTOR x their local
    response (``local_response``) + the motion threshold. jump_pct: the share (%) of all steps
    whose motion exceeds JUMP_MM."""
    if not len(series):
        return {"slip_pct": NAN, "jump_pct": NAN}
    mag = np.linalg.norm(series.dz, axis=1)
    mov = moving(v)
    slip = mag > SLIP_FACTOR * local_response(series, v) + motion_threshold(noise_mm)
    return {"slip_pct": float(100.0 * slip[mov].mean()) if mov.any() else NAN,
            "jump_pct": float(100.0 * (mag > JUMP_MM).mean())}


def drift(series: Series, v: np.ndarray) -> dict[str, float]:
    """drift_mm_per_step: over runs of at least MIN_HOLD held steps in one episode
    (``held_runs``), the median of the speed of a least-squares line through the run's POMs
    (the n + 1 observations around its n steps), mm per step; drift_mm_per_s: the same per
    second, from the steps' times. A line rather than the end points, so that the noise counts
    less (it still adds about sigma sqrt(12) / n^1.5 per step)."""
    per_step, per_s = [], []
    for a, b in held_runs(series, v):
        n = b - a
        speed = float(np.linalg.norm(_line_fit(_run_positions(series, a, b))[0]))
        per_step.append(speed)
        if series.t is not None and np.all(np.isfinite(series.t[a:b])):
            dt = (series.t[b - 1] - series.t[a]) / (n - 1)
            if dt > 0:
                per_s.append(speed / dt)
    return {"drift_mm_per_step": float(np.median(per_step)) if per_step else NAN,
            "drift_mm_per_s": float(np.median(per_s)) if per_s else NAN}


def losses(series: Series) -> dict[str, float]:
    """grasp_loss_per_100: episodes that ended with the grasp lost ('lost') per 100 steps of the
    series; stops_per_100: those that ended 'stopped' (overload, grasp margin, fault)."""
    if not len(series):
        return {"grasp_loss_per_100": NAN, "stops_per_100": NAN}
    ends = [series.ends.get(int(e), "ok") for e in np.unique(series.ep)]
    return {"grasp_loss_per_100": 100.0 * ends.count("lost") / len(series),
            "stops_per_100": 100.0 * ends.count("stopped") / len(series)}


def explore_moving(series: Series, noise_mm: float) -> float:
    """The share of exploratory steps (phase 'explore') whose motion |dz| exceeds the motion
    threshold (issue 22, item 5). NaN without phases, exploratory steps or a noise floor."""
    if series.phase is None or not np.isfinite(noise_mm):
        return NAN
    sel = series.phase == "explore"
    if not sel.any():
        return NAN
    return float((np.linalg.norm(series.dz[sel], axis=1) > motion_threshold(noise_mm)).mean())


def hand_stats(series: Series, noise_mm: float | None = None, step: float | None = None) -> dict[str, float]:
    """Every statistic of STATISTICS for one series. ``noise_mm``: the noise floor to use for the
    thresholds (e.g. measured at rest on another record of the same hand); default: the series'
    own (``noise_floor``, the mean of its two axes). ``step``: the typical step to divide the
    controls by (e.g. of the whole record a part of it comes from); default: the series' own."""
    v = normalised(series, step)
    sx, sy, _source = noise_floor(series, v)
    own = float(np.mean([sx, sy]))
    noise = own if noise_mm is None else float(noise_mm)
    out: dict[str, float] = {"typical_step": typical_step(series.u) if step is None else float(step), "steps": float(len(series)),
                             "noise_mm": own, "noise_x_mm": sx, "noise_y_mm": sy}
    out.update(response(series, v))
    out.update(reversals(series, v, noise))
    out.update(return_ratio(series, v, noise))
    out.update(slips(series, v, noise))
    out.update(drift(series, v))
    out.update(losses(series))
    for k in KS:
        out[f"predict_k{k}"] = predictability(series, v, k, HORIZON)
    out["explore_moving"] = explore_moving(series, noise)
    assert set(out) == set(STATISTICS), set(out) ^ set(STATISTICS)
    return out
