"""`selfid plant check`: what a user needs to know about a backend before trusting it.

* random walk: n increments uniform in [-l, l]^C from the start grasp; is the grasp held?
* workspace scan: from the start, rays in control space (out until the grasp weakens below the
  plant's margin floor or is lost, a servo hits its force limit or its range, or a maximum
  excursion); the ray ends outline the reachable POM region (an object file's ``reach_mm``, what
  trace checks trajectories against), and the largest axis-aligned box around the start POM
  inside it is reported and then checked by driving the POM to the box's corners and edge
  midpoints in closed loop;
* local sensitivity: the Jacobian d z / d u (mm per action unit) at the centre and at the box's
  edges, and how much it changes (the local model is not trivially linear);
* step time: the median wall time of one quasi-static step.

Works on any Plant through its interface. Plants that can snapshot and restore their state
(the simulator) are scanned ray by ray from the same start; others walk back along each ray.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
from matplotlib.path import Path as MplPath

from selfid_cli.core.plant import GraspLost, GraspWeak, Plant, PlantFault, Restorable

Progress = Callable[[str, int, int], None]


def _noop(stage: str, i: int, n: int) -> None:
    pass


def _pos(obs) -> np.ndarray:
    """The POM used for checking: the true one when the backend knows it."""
    return (obs.z_true if obs.z_true is not None else obs.z)[:2]


@dataclasses.dataclass
class RandomWalkResult:
    steps: int
    held: bool
    lost_at: int | None
    reason: str
    step_times_s: list
    settle_steps: list
    pom_range_mm: tuple


def random_walk(plant: Plant, n: int, l: float, rng: np.random.Generator, progress: Progress = _noop) -> RandomWalkResult:
    """n increments uniform in [-l, l]^C from the plant's current state."""
    times: list[float] = []
    settles: list[int | None] = []
    pts = [_pos(plant.observe())]
    for i in range(n):
        u = rng.uniform(-l, l, size=plant.control_dim)
        t0 = time.perf_counter()
        try:
            obs = plant.execute(u)
        except PlantFault as exc:
            return RandomWalkResult(i, False, i, str(exc), times, settles, _range(pts))
        times.append(time.perf_counter() - t0)
        settles.append(plant.status().settle_steps)
        pts.append(_pos(obs))
        progress("random walk", i + 1, n)
    return RandomWalkResult(n, True, None, "", times, settles, _range(pts))


def _range(pts) -> tuple:
    p = np.array(pts)
    return tuple((p.max(axis=0) - p.min(axis=0)).round(3).tolist())


@dataclasses.dataclass
class Ray:
    angle_deg: float
    end: np.ndarray      # last POM with the grasp held (mm, x y)
    reason: str          # weak (margin floor) | lost | force | range | max
    steps: int


def _at_force_limit(plant: Plant) -> bool:
    st = plant.status()
    if st.force_limits is None:
        return False
    return bool(np.any(st.loads >= st.force_limits * 0.999))


def scan_rays(plant: Plant, n_rays: int = 24, step: float = 1.0, max_steps: int = 120,
              progress: Progress = _noop) -> tuple[np.ndarray, list[Ray]]:
    """Rays in control space from the current state. Returns (start POM, rays)."""
    start_state = plant.snapshot() if isinstance(plant, Restorable) else None
    start = _pos(plant.observe())
    rays = []
    for r, ang in enumerate(np.linspace(0.0, 360.0, n_rays, endpoint=False)):
        direction = np.array([np.cos(np.radians(ang)), np.sin(np.radians(ang))]) * step
        end, reason, k = start.copy(), "max", 0
        taken = []
        for k in range(1, max_steps + 1):  # noqa: B007 - k, the steps taken, is reported after the loop
            lo, hi = plant.headroom()
            if np.any(direction < lo - 1e-12) or np.any(direction > hi + 1e-12):
                reason = "range"
                break
            try:
                obs = plant.execute(direction)
            except GraspWeak:  # the plant stopped there, holding the object
                reason = "weak"
                taken.append(direction)
                break
            except GraspLost:
                reason = "lost"
                break
            taken.append(direction)
            if _at_force_limit(plant):
                reason = "force"
                break
            end = _pos(obs)
        rays.append(Ray(float(ang), end, reason, k))
        if isinstance(plant, Restorable):
            plant.restore(start_state)
        else:
            if reason == "lost":
                raise PlantFault("the grasp was lost during the workspace scan; re-grasp the object")
            for d in reversed(taken):
                plant.execute(-d)
        progress("workspace scan", r + 1, n_rays)
    return start, rays


def largest_box(polygon: np.ndarray, centre: np.ndarray, need: tuple[float, float]) -> tuple[float, float]:
    """The axis-aligned box centred on ``centre`` inside ``polygon`` (mm) with the largest
    min(width / need_w, height / need_h); returns (width, height) in mm."""
    path = MplPath(polygon)

    def inside(hx: float, hy: float) -> bool:
        t = np.linspace(-1, 1, 41)
        edges = np.concatenate([np.c_[t * hx, -hy + 0 * t], np.c_[t * hx, hy + 0 * t],
                                np.c_[-hx + 0 * t, t * hy], np.c_[hx + 0 * t, t * hy]])
        return bool(path.contains_points(edges + centre).all())

    aspect = need[1] / need[0]
    lo, hi = 0.0, 100.0
    if not inside(1e-3, 1e-3 * aspect):
        return 0.0, 0.0
    for _ in range(40):  # the box of the trajectories' aspect: bisection on its scale
        mid = 0.5 * (lo + hi)
        if inside(mid, mid * aspect):
            lo = mid
        else:
            hi = mid
    hx, hy = lo, lo * aspect
    # then grow each half-extent on its own as far as it goes
    for _ in range(2):
        a, b = hx, 100.0
        for _ in range(30):
            m = 0.5 * (a + b)
            a, b = (m, b) if inside(m, hy) else (a, m)
        hx = a
        a, b = hy, 100.0
        for _ in range(30):
            m = 0.5 * (a + b)
            a, b = (m, b) if inside(hx, m) else (a, m)
        hy = a
    return 2 * hx, 2 * hy


def estimate_jacobian(plant: Plant, delta: float = 0.5) -> np.ndarray:
    """Central-difference Jacobian dz/du (2 x C), mm per action unit, by out-and-back moves."""
    C = plant.control_dim
    J = np.zeros((2, C))
    for k in range(C):
        e = np.zeros(C)
        e[k] = delta
        zp = _pos(plant.execute(e))
        zm = _pos(plant.execute(-2 * e))
        plant.execute(e)
        J[:, k] = (zp - zm) / (2 * delta)
    return J


def drive_to(plant: Plant, target: np.ndarray, tol: float = 0.1, max_steps: int = 200,
             max_step_units: float = 2.0) -> tuple[bool, np.ndarray]:
    """Drive the POM to ``target`` (mm) with Jacobian steps (re-estimated as it goes)."""
    z = _pos(plant.observe())
    for i in range(max_steps):
        err = target - z
        if np.linalg.norm(err) <= tol:
            return True, z
        if i % 5 == 0:
            J = estimate_jacobian(plant)
        u = np.linalg.lstsq(J, err, rcond=None)[0]
        norm = np.max(np.abs(u))
        if norm > max_step_units:
            u *= max_step_units / norm
        z = _pos(plant.execute(u))
    return bool(np.linalg.norm(target - z) <= tol), z


def jacobian_change(J0: np.ndarray, J1: np.ndarray) -> float:
    """Relative change ||J1 - J0||_F / ||J0||_F."""
    return float(np.linalg.norm(J1 - J0) / np.linalg.norm(J0))


@dataclasses.dataclass
class Measurement:
    """The measured POM at rest against the true one (when the backend knows it).

    spread_mm: std of each axis over repeated observations; bias_mm: mean of measured - true
    (None without ground truth); failed_frames: share of camera frames without a detection
    (None when the backend does not report frames)."""

    n: int
    spread_mm: np.ndarray
    bias_mm: np.ndarray | None
    failed_frames: float | None


def measure_at_rest(plant: Plant, n: int = 30) -> Measurement:
    """n observations without moving."""
    st0 = plant.status().detail
    obs = [plant.observe() for _ in range(n)]
    z = np.array([o.z for o in obs])
    truth = [o.z_true for o in obs]
    bias = None if truth[0] is None else (z - np.array(truth)).mean(axis=0)
    st1 = plant.status().detail
    failed = None
    if "camera_frames" in st1:
        frames = st1["camera_frames"] - st0["camera_frames"]
        ok = st1["camera_sightings"] - st0["camera_sightings"]
        failed = 1.0 - ok / frames if frames else None
    return Measurement(n, z.std(axis=0), bias, failed)


def hysteresis(plant: Plant, units: float = 2.0) -> np.ndarray:
    """For each control: the POM's distance from where it was after +units then -units (mm):
    zero for a hand without friction or backlash."""
    C = plant.control_dim
    out = np.zeros(C)
    for k in range(C):
        e = np.zeros(C)
        e[k] = units
        z0 = _pos(plant.observe())
        plant.execute(e)
        out[k] = float(np.linalg.norm(_pos(plant.execute(-e)) - z0))
    return out
