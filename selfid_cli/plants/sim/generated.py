"""Generated held-out objects for the simulated hand: ``gen:convex:SEED`` wherever an object is
named (the command line, an experiment file's grid), drawn from
``numpy.random.default_rng([3, SEED])`` so a name always means the same object.

Each is a random convex polygon (up to 10 vertices) within the ranges of the shipped objects
(configs/objects/*.yaml; the paper's five): 36-60 mm across the fingers (pill bottle .. mustard
bottle), 36-54 mm deep (pill bottle .. apple), friction 0.9-1.2 (pill bottle .. orange cube),
mass 0.03-0.15 kg (orange cube .. apple, mustard bottle), the tag 20-95 mm above the fingers'
plane (orange cube .. mustard bottle) and up to 4 mm (x) and 6 mm (y) off the reference point
(toy airplane, mustard bottle). Its reachable region is not measured (no ``reach_mm``): the
generated trajectories (core/generated.py) keep inside a box that lies within 70 % of every
shipped object's measured region, and a trace whose grasp weakens stops, holding the object
(docs/sim.md).
"""

from __future__ import annotations

import numpy as np

from selfid_cli.core.generated import parse_name
from selfid_cli.plants.sim.objects import ObjectConfig, ShapeConfig, TagConfig

OBJECT_KINDS = {"convex": 3}
WIDTH_MM, DEPTH_MM = (36.0, 60.0), (36.0, 54.0)
FRICTION, MASS_KG, TAG_HEIGHT_MM = (0.9, 1.2), (0.03, 0.15), (20.0, 95.0)
TAG_OFFSET_MM = (4.0, 6.0)


def _turn(a, b, c) -> float:
    """The z of (b - a) x (c - a): > 0 when a, b, c turn counter-clockwise."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull, counter-clockwise, without collinear points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 1e-6:
                out.pop()
            out.append(p)
        return out[:-1]
    return np.array(half(pts) + half(pts[::-1]))


def generated_object(name: str) -> ObjectConfig:
    """The object ``gen:convex:SEED`` (GeneratedNameError for a bad name)."""
    kind, seed = parse_name(name, OBJECT_KINDS, "object")
    rng = np.random.default_rng([OBJECT_KINDS[kind], seed])
    width, depth = rng.uniform(*WIDTH_MM), rng.uniform(*DEPTH_MM)
    # 6-10 vertices round a circle, each angle jittered by up to 0.3 of the even spacing and each
    # radius 0.85-1: as round as the shipped shapes (a circle, an ellipse, rounded rectangles, a
    # heptagon); their hull, stretched to the drawn width and depth
    n = int(rng.integers(6, 11))
    ang = rng.uniform(0, 2 * np.pi) + 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
    r = rng.uniform(0.85, 1.0, n)
    hull = _hull(np.c_[r * np.cos(ang), r * np.sin(ang)])
    lo, hi = hull.min(axis=0), hull.max(axis=0)
    verts = (hull - (lo + hi) / 2) / (hi - lo) * np.array([width, depth])
    shape = ShapeConfig(type="polygon", vertices_mm=tuple((round(float(x), 2), round(float(y), 2)) for x, y in verts))
    tag = TagConfig(offset_mm=(round(float(rng.uniform(-1, 1) * TAG_OFFSET_MM[0]), 1),
                               round(float(rng.uniform(-1, 1) * TAG_OFFSET_MM[1]), 1)),
                    height_mm=round(float(rng.uniform(*TAG_HEIGHT_MM)), 1))
    return ObjectConfig(name=f"gen:{kind}:{seed}",
                        description=f"generated: a random convex {len(verts)}-gon {width:.0f} x {depth:.0f} mm",
                        shape=shape, mass_kg=round(float(rng.uniform(*MASS_KG)), 3),
                        friction=round(float(rng.uniform(*FRICTION)), 2), tag=tag)
