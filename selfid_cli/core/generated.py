"""Generated held-out tasks: seeded random trajectories that no one has tuned to.

A name ``gen:KIND:SEED`` stands for one of them wherever a trajectory is named (the command
line, an experiment file's grid): ``gen:polygon:17`` a random polygon, ``gen:curve:4`` a
smooth closed curve, each drawn from ``numpy.random.default_rng([KIND_TAG, SEED])`` so a name
always means the same keypoints. (Generated objects, ``gen:convex:SEED``, belong to the
simulator: selfid_cli/plants/sim/generated.py.)

Both kinds are relative to the start POM, traced in path mode, start with a leg from the start
to the shape, go once round it and end where the round began; keypoints are at most
``MAX_STEP_MM`` apart (as the shipped ones). They stay inside ``BOX_MM``: x in [-4, 4] mm,
y in [-3.5, 3.5] mm around the start -- the extent of the shipped triangle, square and spiral --
which lies inside 70 % (sim.grasp.reach_fraction) of the reachable region `selfid plant check`
measured for every shipped object (their reach_mm; tests/test_generated.py checks it).
"""

from __future__ import annotations

import math

import numpy as np

from selfid_cli.core.trajectory import Trajectory

PREFIX = "gen:"
TRAJECTORY_KINDS = {"polygon": 1, "curve": 2}   # kind -> the tag that seeds its draws
BOX_MM = (4.0, 3.5)                              # half-widths (x, y) of the region, mm
MAX_STEP_MM = 3.0                                 # largest distance between keypoints, mm
MAX_SEED = 2**32 - 1


class GeneratedNameError(ValueError):
    """A ``gen:`` name that names nothing: the message says what a good one is."""


def is_generated(name: str) -> bool:
    return str(name).startswith(PREFIX)


def parse_name(name: str, kinds: dict[str, int], what: str) -> tuple[str, int]:
    """(kind, seed) of ``gen:KIND:SEED``; ``kinds`` the known kinds of ``what``."""
    parts = str(name).split(":")
    good = f"gen:KIND:SEED with KIND one of {', '.join(kinds)} and SEED an integer 0..{MAX_SEED}"
    if len(parts) != 3 or parts[0] != "gen":
        raise GeneratedNameError(f"generated {what} {name!r}: expected {good}")
    kind, seed = parts[1], parts[2]
    if kind not in kinds:
        raise GeneratedNameError(f"generated {what} {name!r}: unknown kind {kind!r}; expected {good}")
    if not seed.isdigit() or int(seed) > MAX_SEED:
        raise GeneratedNameError(f"generated {what} {name!r}: seed {seed!r} is not an integer 0..{MAX_SEED}")
    return kind, int(seed)


def _densify(points: np.ndarray) -> np.ndarray:
    """Points with keypoints inserted so that consecutive ones are at most MAX_STEP_MM apart
    (the start, the origin, counts as the point before the first)."""
    out: list[np.ndarray] = []
    prev = np.zeros(2)
    for p in points:
        n = max(1, math.ceil(float(np.linalg.norm(p - prev)) / MAX_STEP_MM - 1e-9))
        out.extend(prev + (p - prev) * k / n for k in range(1, n + 1))
        prev = p
    return np.array(out)


def _fit_box(loop: np.ndarray) -> np.ndarray:
    """The closed shape scaled about the start so that it (and the start) lies in BOX_MM."""
    reach = np.max(np.abs(loop) / np.asarray(BOX_MM), axis=None)
    return loop / reach if reach > 1 else loop


def _polygon(rng: np.random.Generator) -> np.ndarray:
    """3-6 vertices at sorted random angles around a centre near the start, radii 2-4 mm (a
    simple polygon: star-shaped about its centre), run either way round."""
    k = int(rng.integers(3, 7))
    gaps = rng.uniform(0.5, 1.5, k)
    ang = rng.uniform(0, 2 * np.pi) + np.cumsum(2 * np.pi * gaps / gaps.sum())
    r = rng.uniform(2.0, 4.0, k)
    centre = rng.uniform(-0.5, 0.5, 2)
    verts = centre + np.c_[r * np.cos(ang), r * np.sin(ang)]
    return verts[::-1] if rng.uniform() < 0.5 else verts


def _curve(rng: np.random.Generator) -> np.ndarray:
    """A smooth closed curve r(t) = R (1 + a2 cos(2t + p2) + a3 cos(3t + p3)), R 2-3.5 mm, a_k up
    to 0.2, around a centre near the start, sampled every ~1.2 mm of arc (as the shipped spiral)."""
    R = rng.uniform(2.0, 3.5)
    a = rng.uniform(0.0, 0.2, 2)
    ph = rng.uniform(0, 2 * np.pi, 3)
    centre = rng.uniform(-0.5, 0.5, 2)
    n = max(8, int(round(2 * np.pi * R / 1.2)))
    t = ph[2] + np.linspace(0, 2 * np.pi, n, endpoint=False) * (1 if rng.uniform() < 0.5 else -1)
    rad = R * (1 + a[0] * np.cos(2 * t + ph[0]) + a[1] * np.cos(3 * t + ph[1]))
    return centre + np.c_[rad * np.cos(t), rad * np.sin(t)]


def generated_trajectory(name: str) -> Trajectory:
    """The trajectory ``gen:polygon:SEED`` or ``gen:curve:SEED`` (GeneratedNameError if neither)."""
    kind, seed = parse_name(name, TRAJECTORY_KINDS, "trajectory")
    rng = np.random.default_rng([TRAJECTORY_KINDS[kind], seed])
    shape = _fit_box(_polygon(rng) if kind == "polygon" else _curve(rng))
    points = _densify(np.vstack([shape, shape[:1]]))  # once round, back to where the round began
    return Trajectory(name=f"gen:{kind}:{seed}", keypoints=np.round(points, 3), relative=True, mode="path")
