"""Objects of the simulated plant: planar cross-sections, read from configs/objects/*.yaml.

Each object is the cross-section of a real object in the plane the fingers move in (x across
the fingers, y away from the palm), extruded to a prism for MuJoCo. Shapes:

  circle             diameter_mm
  ellipse            width_mm (x), depth_mm (y)
  rounded_rectangle  width_mm, depth_mm, corner_radius_mm (0 = sharp corners)
  polygon            vertices_mm: convex, counter-clockwise [[x, y], ...] around the reference point
  compound           parts: a list of the shapes above, each with offset_mm and angle_deg

The POM is the AprilTag's centre on the object's top: ``tag.offset_mm`` from the reference
point (object frame) at ``tag.height_mm`` above the fingers' plane.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Literal

import numpy as np

from selfid_cli.config.resources import resolve, shipped_dir
from selfid_cli.config.typedyaml import build, load_yaml
from selfid_cli.core.params import ParamError, param, params
from selfid_cli.errors import UserError

ShapeType = Literal["circle", "ellipse", "rounded_rectangle", "polygon"]
MAX_SIZE_MM = 150.0  # the Model O's fingers close around objects of a few cm to ~10 cm


@params
class ShapeConfig:
    """One convex planar shape; the fields used depend on ``type``."""

    type: ShapeType = param(help="circle, ellipse, rounded_rectangle or polygon")
    diameter_mm: float | None = param(default=None, help="circle: diameter, mm", gt=0)
    width_mm: float | None = param(default=None, help="ellipse, rounded_rectangle: extent across the fingers (x), mm", gt=0)
    depth_mm: float | None = param(default=None, help="ellipse, rounded_rectangle: extent away from the palm (y), mm", gt=0)
    corner_radius_mm: float = param(default=0.0, help="rounded_rectangle: corner radius, mm", ge=0)
    vertices_mm: tuple[tuple[float, float], ...] | None = param(default=None, help="polygon: convex, counter-clockwise vertices, mm")
    offset_mm: tuple[float, float] = param(default=(0.0, 0.0), help="position of this shape's centre in the object frame, mm (within 150 mm)", ge=-150, le=150)
    angle_deg: float = param(default=0.0, help="rotation of this shape in the object frame, degrees")

    def __post_init__(self) -> None:
        need = {"circle": ("diameter_mm",), "ellipse": ("width_mm", "depth_mm"),
                "rounded_rectangle": ("width_mm", "depth_mm"), "polygon": ("vertices_mm",)}[self.type]
        for name in need:
            if getattr(self, name) is None:
                raise ParamError(name, f"required for a {self.type}")
        if self.type == "rounded_rectangle":
            assert self.width_mm is not None and self.depth_mm is not None  # required, checked just above
            if 2 * self.corner_radius_mm > min(self.width_mm, self.depth_mm):
                raise ParamError("corner_radius_mm", "must be at most half the smaller side")
        if self.type == "polygon":
            v = np.asarray(self.vertices_mm, dtype=float)
            if len(v) < 3:
                raise ParamError("vertices_mm", "a polygon needs at least 3 vertices")
            e = np.roll(v, -1, axis=0) - v
            cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
            if np.any(cross <= 1e-9):
                raise ParamError("vertices_mm", "must be convex and counter-clockwise (no three in a line)")

    def outline(self, n: int = 64) -> np.ndarray:
        """The shape's boundary as a counter-clockwise polygon in the object frame, (n, 2) mm."""
        if self.type == "circle":
            assert self.diameter_mm is not None  # required for a circle (__post_init__)
            th = np.linspace(0, 2 * np.pi, n, endpoint=False)
            pts = 0.5 * self.diameter_mm * np.c_[np.cos(th), np.sin(th)]
        elif self.type == "ellipse":
            assert self.width_mm is not None and self.depth_mm is not None  # required for an ellipse (__post_init__)
            th = np.linspace(0, 2 * np.pi, n, endpoint=False)
            pts = np.c_[0.5 * self.width_mm * np.cos(th), 0.5 * self.depth_mm * np.sin(th)]
        elif self.type == "rounded_rectangle":
            assert self.width_mm is not None and self.depth_mm is not None  # required (__post_init__)
            r = self.corner_radius_mm
            hx, hy = 0.5 * self.width_mm - r, 0.5 * self.depth_mm - r
            if r <= 0:
                pts = np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
            else:
                k = max(2, n // 4)
                pts_l = []
                for cx, cy, a0 in ((hx, -hy, -90), (hx, hy, 0), (-hx, hy, 90), (-hx, -hy, 180)):
                    a = np.radians(np.linspace(a0, a0 + 90, k))
                    pts_l.append(np.c_[cx + r * np.cos(a), cy + r * np.sin(a)])
                pts = np.vstack(pts_l)
        else:
            pts = np.asarray(self.vertices_mm, dtype=float)
        c, s = math.cos(math.radians(self.angle_deg)), math.sin(math.radians(self.angle_deg))
        return pts @ np.array([[c, s], [-s, c]]) + np.asarray(self.offset_mm)


@params
class TagConfig:
    offset_mm: tuple[float, float] = param(default=(0.0, 0.0), help="POM (tag centre) in the object frame, mm (within 150 mm: on the object, whose size is at most MAX_SIZE_MM)", ge=-150, le=150)
    height_mm: float = param(default=60.0, help="tag height above the fingers' plane: the POM's z, mm (at most 500: the camera looks down on the hand)", ge=0, le=500)


@params
class ObjectConfig:
    """An object for the simulated hand."""

    name: str = param(help="short name")
    description: str = param(default="", help="what real object this is and how the shape approximates it")
    shape: ShapeConfig | None = param(default=None, help="a single convex shape (or use parts)")
    parts: tuple[ShapeConfig, ...] = param(default=(), help="a compound object: several convex shapes")
    mass_kg: float = param(default=0.05, help="mass, kg (at most 5: many times what a Model O holds in-hand; the shipped objects weigh 0.03-0.15)", gt=0, le=5)
    friction: float = param(default=1.0, help="sliding friction coefficient against the finger pads (at most 5: rubber on rubber is about 1-2)", gt=0, le=5)
    tag: TagConfig = param(default_factory=TagConfig, help="the AprilTag whose centre is the POM")
    place_y_mm: float | None = param(default=None, help="where the object's reference point is held, mm from the palm (default: hand.grasp_y_mm)", gt=0)
    reach_mm: tuple[tuple[float, float], ...] | None = param(
        default=None, help="the reachable POM region around the start grasp, as `selfid plant check` measures it "
        "(ray ends, mm from the start, counter-clockwise); trace refuses trajectories outside (sim.grasp.reach_fraction of) it")

    def __post_init__(self) -> None:
        if (self.shape is None) == (len(self.parts) == 0):
            raise ParamError("shape", "give exactly one of 'shape' or 'parts'")
        size = max(self.width_mm(), self.depth_mm())
        if size > MAX_SIZE_MM:
            raise ParamError("shape" if self.shape is not None else "parts",
                             f"the object is {size:.0f} mm across; the hand holds objects up to {MAX_SIZE_MM:.0f} mm")
        if self.reach_mm is not None and len(self.reach_mm) < 3:
            raise ParamError("reach_mm", "a region needs at least 3 points")

    @property
    def shapes(self) -> tuple[ShapeConfig, ...]:
        return (self.shape,) if self.shape is not None else self.parts

    def outlines(self) -> list[np.ndarray]:
        return [s.outline() for s in self.shapes]

    def width_mm(self) -> float:
        """Extent across the fingers (x), mm."""
        pts = np.vstack(self.outlines())
        return float(pts[:, 0].max() - pts[:, 0].min())

    def depth_mm(self) -> float:
        pts = np.vstack(self.outlines())
        return float(pts[:, 1].max() - pts[:, 1].min())


def load_object(name_or_path: str | Path) -> ObjectConfig:
    """A shipped object by name ('pill_bottle') or a user's object file by path.

    A user's file may not take a shipped object's name for another object: sessions, logs and
    reports know objects by name, and would mix the two. A name ``gen:convex:SEED`` is a
    generated object (plants/sim/generated.py)."""
    from selfid_cli.core.generated import GeneratedNameError, is_generated
    if is_generated(str(name_or_path)):
        from selfid_cli.plants.sim.generated import generated_object
        try:
            return generated_object(str(name_or_path))
        except GeneratedNameError as exc:
            raise UserError(str(exc)) from None
    path = resolve("objects", str(name_or_path))
    doc = load_yaml(path)
    data = doc.data if isinstance(doc.data, dict) else doc.data
    if isinstance(data, dict) and "name" not in data:
        data = {**data, "name": Path(path).stem}
    obj = build(ObjectConfig, doc, data)
    shipped = shipped_dir("objects") / f"{obj.name}.yaml"
    if shipped.is_file() and not _same_file(shipped, Path(path)):
        own = load_object(obj.name)
        if _shape_of(own) != _shape_of(obj):
            raise doc.error(("name",), f"{obj.name!r} is the name of a shipped object, and this file describes "
                                       "another one; give it a name of its own")
    return obj


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _shape_of(obj: ObjectConfig) -> ObjectConfig:
    """An object without what does not change it (its description, its measured reach)."""
    return dataclasses.replace(obj, description="", reach_mm=None)
