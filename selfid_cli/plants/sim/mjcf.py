"""MJCF for the planar Model O and an object, generated from SimConfig + ObjectConfig.

Frame: x across the fingers (toward the thumb), y away from the palm, z up toward the camera;
MuJoCo works in metres, kilograms, seconds. Contact settings follow measurements on this hand
(docs/sim.md): condim 3 with an elliptic cone (condim 4 lost grasps), noslip
iterations against creep, fixed 1 ms step, no gravity (the object moves in a horizontal plane).
"""

from __future__ import annotations

import math

import numpy as np

from selfid_cli.plants.sim.config import SimConfig
from selfid_cli.plants.sim.objects import ObjectConfig, ShapeConfig

_HALF_HEIGHT_M = 0.015  # half the extrusion height of the object prism


def _f(x: float) -> str:
    return f"{x:.9g}"


def _shape_geom(shape: ShapeConfig, index: int, mass: float, rgba: str) -> tuple[str, str]:
    """(asset xml, geom xml) for one convex shape, in the object's body frame."""
    ox, oy = (v / 1000.0 for v in shape.offset_mm)
    angle = math.radians(shape.angle_deg)
    quat = f"{_f(math.cos(angle / 2))} 0 0 {_f(math.sin(angle / 2))}"
    common = f'name="obj{index}" pos="{_f(ox)} {_f(oy)} 0" quat="{quat}" mass="{_f(mass)}" rgba="{rgba}"'
    h = _HALF_HEIGHT_M
    if shape.type == "circle":
        assert shape.diameter_mm is not None  # required for a circle (ShapeConfig.__post_init__)
        return "", f'<geom {common} type="cylinder" size="{_f(shape.diameter_mm / 2000)} {_f(h)}"/>'
    if shape.type == "ellipse":
        assert shape.width_mm is not None and shape.depth_mm is not None  # required (ShapeConfig.__post_init__)
        return "", (f'<geom {common} type="ellipsoid" size="{_f(shape.width_mm / 2000)} '
                    f'{_f(shape.depth_mm / 2000)} {_f(h)}"/>')
    if shape.type == "rounded_rectangle" and shape.corner_radius_mm == 0:
        assert shape.width_mm is not None and shape.depth_mm is not None  # required (ShapeConfig.__post_init__)
        return "", (f'<geom {common} type="box" size="{_f(shape.width_mm / 2000)} '
                    f'{_f(shape.depth_mm / 2000)} {_f(h)}"/>')
    # rounded rectangles and polygons: a convex prism mesh (outline without the shape's own pose)
    plain = ShapeConfig(**{**shape.__dict__, "offset_mm": (0.0, 0.0), "angle_deg": 0.0})
    pts = plain.outline(n=48) / 1000.0
    verts = np.vstack([np.c_[pts, np.full(len(pts), -h)], np.c_[pts, np.full(len(pts), h)]])
    asset = f'<mesh name="objmesh{index}" vertex="{" ".join(_f(v) for v in verts.ravel())}"/>'
    return asset, f'<geom {common} type="mesh" mesh="objmesh{index}"/>'


def _friction(value: float, always: bool = False) -> str:
    # MuJoCo's friction loss is a soft constraint: with its default impedance a loaded joint
    # creeps on at ~1e-2 rad/s and a step never settles; a near-hard impedance stops the creep
    # (velocities below the settle threshold within ~250 physics steps)
    if value <= 0 and not always:  # always: set at run time (effect 9, friction from tension)
        return ""
    return f' frictionloss="{_f(value)}" solreffriction="0.002 1" solimpfriction="0.9999 0.9999 0.001 0.5 2"'



def _finger(cfg: SimConfig, name: str, x_mm: float, axis_sign: int, mult: int, joint_friction_Nm: float = 0.0) -> str:
    f = cfg.hand.finger
    # effect 9: compliant pads (a softer contact); else the default's
    pad = (f' solref="{_f(cfg.effects.tension_friction.pad_timeconst_s)} 1.0"' if cfg.on("tension_friction") else "")
    L1, L2, r = f.proximal_length_mm / 1000, f.distal_length_mm / 1000, f.link_radius_mm / 1000
    joint = (f'axis="0 0 {axis_sign}" springref="{_f(f.spring_rest_rad)}" range="0 {_f(f.joint_max_rad)}" '
             f'armature="1e-5"{_friction(joint_friction_Nm * mult)}')
    return f"""
    <body name="{name}1" pos="{_f(x_mm / 1000)} 0 0">
      <joint name="{name}1" {joint} stiffness="{_f(f.spring_proximal_Nm_per_rad * mult)}" damping="{_f(f.joint_damping_Nms_per_rad * mult)}"/>
      <geom name="{name}1g" type="capsule" fromto="0 0 0 0 {_f(L1)} 0" size="{_f(r)}" mass="0.012" rgba=".3 .3 .3 1"{pad}/>
      <body name="{name}2" pos="0 {_f(L1)} 0">
        <joint name="{name}2" {joint} stiffness="{_f(f.spring_distal_Nm_per_rad * mult)}" damping="{_f(f.joint_damping_Nms_per_rad * mult)}"/>
        <geom name="{name}2g" type="capsule" fromto="0 0 0 0 {_f(L2)} 0" size="{_f(r)}" mass="0.008" rgba=".2 .2 .6 1"{pad}/>
      </body>
    </body>"""


def build_mjcf(cfg: SimConfig, obj: ObjectConfig, placement: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> str:
    """The MJCF text of the hand holding ``obj`` at its placement (before the grasp closes).

    ``placement``: (dx mm, dy mm, angle rad) off the nominal placement, where a person handed it
    in (the hardware profile's new grasp each run). Friction along the tendons and in the joints
    comes from the hardware profile's friction effect when it applies."""
    hand, act, ph = cfg.hand, cfg.actuator, cfg.physics
    f = hand.finger
    mult = hand.coupled_fingers
    half = hand.base_spacing_mm / 2
    place_y = (obj.place_y_mm if obj.place_y_mm is not None else hand.grasp_y_mm) / 1000
    shapes = obj.shapes
    assets, geoms = [], []
    for i, s in enumerate(shapes):
        a, g = _shape_geom(s, i, obj.mass_kg / len(shapes), ".8 .45 .1 1")
        assets.append(a)
        geoms.append(g)
    tag = obj.tag
    kp_a = act.stiffness_N_per_mm * 1000 * mult
    kp_b = act.stiffness_N_per_mm * 1000
    ctrl_max = act.target_max_units * act.mm_per_unit / 1000
    palm_half = max(half - f.link_radius_mm - 3.0, 1.0) / 1000
    fr = cfg.effects.friction
    tendon_N, joint_Nm = (fr.tendon_N, fr.joint_Nm) if cfg.on("friction") else (0.0, 0.0)
    tension = cfg.on("tension_friction")
    dx, dy, angle = placement
    pose = f'pos="{_f(dx / 1000)} {_f(place_y + dy / 1000)} 0"' if (dx, dy) != (0.0, 0.0) else f'pos="0 {_f(place_y)} 0"'
    if angle != 0.0:
        pose += f' quat="{_f(math.cos(angle / 2))} 0 0 {_f(math.sin(angle / 2))}"'
    return f"""<mujoco model="selfid_model_o_planar">
  <compiler angle="radian"/>
  <option timestep="{_f(ph.timestep_s)}" gravity="0 0 0" integrator="implicitfast" cone="elliptic"
          impratio="10" noslip_iterations="{ph.noslip_iterations}" solver="Newton" iterations="50" tolerance="1e-10"/>
  <default>
    <geom condim="3" friction="{_f(obj.friction)} 0.005 0.0001" solref="0.004 1.0" solimp="0.95 0.99 0.001"/>
  </default>
  <asset>{"".join(assets)}</asset>
  <worldbody>
    <geom name="palm" type="box" pos="0 {_f(hand.palm_y_mm / 1000 - 0.005)} 0" size="{_f(palm_half)} 0.005 0.02" rgba=".5 .5 .5 1"/>
    {_finger(cfg, "A", -half, -1, mult, joint_Nm)}
    {_finger(cfg, "B", half, 1, 1, joint_Nm)}
    <body name="object" {pose}>
      <joint name="obj_x" type="slide" axis="1 0 0" damping="0.5"/>
      <joint name="obj_y" type="slide" axis="0 1 0" damping="0.5"/>
      <joint name="obj_rot" type="hinge" axis="0 0 1" damping="0.0005"/>
      {"".join(geoms)}
      <site name="pom" pos="{_f(tag.offset_mm[0] / 1000)} {_f(tag.offset_mm[1] / 1000)} {_f(tag.height_mm / 1000)}" size="0.002"/>
    </body>
  </worldbody>
  <contact>
    <exclude body1="A1" body2="B1"/>
    <exclude body1="world" body2="A1"/>
    <exclude body1="world" body2="B1"/>
  </contact>
  <equality><weld name="hand_in" body1="object"/></equality>
  <tendon>
    <fixed name="tendonA"{_friction(tendon_N * mult, tension)}><joint joint="A1" coef="{_f(f.pulley_proximal_mm / 1000)}"/><joint joint="A2" coef="{_f(f.pulley_distal_mm / 1000)}"/></fixed>
    <fixed name="tendonB"{_friction(tendon_N, tension)}><joint joint="B1" coef="{_f(f.pulley_proximal_mm / 1000)}"/><joint joint="B2" coef="{_f(f.pulley_distal_mm / 1000)}"/></fixed>
  </tendon>
  <actuator>
    <position name="servoA" tendon="tendonA" kp="{_f(kp_a)}" dampratio="1" forcelimited="true"
              forcerange="0 {_f(act.force_limit_N * mult)}" ctrlrange="0 {_f(ctrl_max)}"/>
    <position name="servoB" tendon="tendonB" kp="{_f(kp_b)}" dampratio="1" forcelimited="true"
              forcerange="0 {_f(act.force_limit_N)}" ctrlrange="0 {_f(ctrl_max)}"/>
  </actuator>
</mujoco>
"""
