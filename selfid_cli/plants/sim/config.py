"""Parameters of the simulated Model O (configs/sim.yaml), with units.

The hand is planar: finger A stands for the two coupled fingers of the Model O (one control,
their springs, stiffness and force limit doubled: ``coupled_fingers``), finger B is the thumb
(the other control). Both fingers are two links on hinge joints with preloaded return springs,
flexed by a tendon over a pulley at each joint; the tendon is pulled by a position servo
through a spool, pull-only and force-limited. The object slides and turns in the plane.
"""

from __future__ import annotations

import math
from typing import Literal

from selfid_cli.core.params import ParamError, param, params
from selfid_cli.plants.sim.profile import Effects, Event

# C, the number of controls: finger A's tendon (the coupled fingers) and finger B's (the thumb).
CONTROLS = 2


@params
class FingerConfig:
    """One finger (the thumb and each of the coupled fingers are alike)."""

    proximal_length_mm: float = param(default=62.0, help="proximal link, joint to joint, mm (at most 300: a hand, not an arm)", gt=0, le=300)
    distal_length_mm: float = param(default=48.0, help="distal link, joint to tip centre, mm (at most 300: a hand, not an arm)", gt=0, le=300)
    link_radius_mm: float = param(default=9.0, help="half the link thickness (capsule radius, the pad surface), mm (at most 50: a finger)", gt=0, le=50)
    pulley_proximal_mm: float = param(default=8.0, help="tendon moment arm at the proximal joint, mm (at most 50: a finger's joint)", gt=0, le=50)
    pulley_distal_mm: float = param(default=8.0, help="tendon moment arm at the distal joint, mm (at most 50: a finger's joint)", gt=0, le=50)
    spring_proximal_Nm_per_rad: float = param(default=0.2, help="return-spring stiffness at the proximal joint, N m/rad (at most 100: 500x the default)", gt=0, le=100)
    spring_distal_Nm_per_rad: float = param(default=0.1, help="return-spring stiffness at the distal joint, N m/rad (at most 100: 1000x the default)", gt=0, le=100)
    spring_rest_rad: float = param(default=-0.2, help="spring rest angle; below the joint's lower limit (0), so the springs are preloaded open, rad", le=0)
    joint_max_rad: float = param(default=1.9, help="joint range is [0, joint_max]: 0 is straight (open), rad (at most 3.2: a hinge turns at most half a turn)", gt=0, le=3.2)
    joint_damping_Nms_per_rad: float = param(default=0.04, help="joint damping, N m s/rad (at most 100: 2500x the default)", ge=0, le=100)


@params
class HandConfig:
    base_spacing_mm: float = param(default=90.0, help="distance between the proximal joints of finger A and the thumb, mm (at most 500: a hand)", gt=0, le=500)
    palm_y_mm: float = param(default=10.0, help="palm surface, mm from the line of the proximal joints (at most 300: a hand)", ge=0, le=300)
    grasp_y_mm: float = param(default=85.0, help="where an object is held when handed in (its reference point), mm from the joints (at most 500: a hand)", gt=0, le=500)
    coupled_fingers: int = param(default=2, help="fingers lumped into finger A (the Model O's two parallel fingers) (at most 5: fingers of a hand)", ge=1, le=5)
    finger: FingerConfig = param(default_factory=FingerConfig, help="each finger's geometry and springs")


@params
class ActuatorConfig:
    """The servos. One action unit is one degree of spool rotation (docs/sim.md, "Units")."""

    spool_radius_mm: float = param(default=6.0, help="tendon spool radius on the servo horn: tendon mm per radian (at most 100: a servo horn)", gt=0, le=100)
    ticks_per_rev: int = param(default=4096, help="servo resolution, targets are quantized to it (0: no quantization) (at most 1.04858e+06: a 20-bit encoder)", ge=0, le=1048576)
    stiffness_N_per_mm: float = param(default=40.0, help="position-servo + tendon stiffness along one finger's tendon, N/mm (at most 10000: 250x the default)", gt=0, le=10000)
    force_limit_N: float = param(default=100.0, help="tendon force limit of one finger's servo (current limit x spool), N (at most 10000: 100x the default)", gt=0, le=10000)
    target_max_units: float = param(default=280.0, help="upper end of the target range, action units (0 = tendon slack, open) (at most 3600: ten turns of the spool)", gt=0, le=3600)

    @property
    def mm_per_unit(self) -> float:
        """Tendon excursion per action unit (one degree of spool rotation), mm."""
        return self.spool_radius_mm * math.pi / 180.0

    @property
    def units_per_tick(self) -> float:
        return 360.0 / self.ticks_per_rev if self.ticks_per_rev else 0.0


@params
class GraspConfig:
    """How the start grasp is made: close each finger until it touches, then squeeze."""

    close_step_units: float = param(default=0.5, help="target increment per closing step, action units (at most 100: a closing step)", gt=0, le=100)
    preload_units: float = param(default=30.0, help="squeeze added to both fingers after contact, action units (at most 1000: the target range)", ge=0, le=1000)
    min_contact_force_N: float = param(default=0.05, help="a finger holds the object if its contact normal force exceeds this, N (at most 1000: a finger's force)", ge=0, le=1000)
    margin_floor_N: float = param(
        default=0.5, help="stop the run (status grasp_weak), the object still held, when a finger's contact force on "
        "it falls below this (it falls smoothly to 0 as the grasp opens; 0: never stop), N", ge=0)
    reach_fraction: float = param(
        default=0.7, help="share of an object's measured reach (its file's reach_mm) a trajectory may use in each "
        "direction before trace refuses it (--force: trace anyway)", gt=0, le=1)


@params
class PhysicsConfig:
    timestep_s: float = param(default=0.001, help="MuJoCo timestep (keep fixed: it shifts the quasi-static path), s (at most 0.01: 10x the default; MuJoCo's contacts go unstable beyond)", gt=0, le=0.01)
    settle_velocity: float = param(default=1e-4, help="a step has settled when every |qvel| is below this (m/s, rad/s) (at most 1: m/s: not at rest)", gt=0, le=1.0)
    settle_chunk: int = param(default=10, help="physics steps between settle checks (at most 100000: a step's physics)", ge=1, le=100000)
    max_settle_steps: int = param(default=2000, help="cap on physics steps per control step (at most 1e+06: 1000 s of simulated time a step)", ge=1, le=1000000)
    noslip_iterations: int = param(default=10, help="MuJoCo noslip iterations (stops creep of the held object) (at most 1000: 100x the default)", ge=0, le=1000)


@params
class NoiseConfig:
    pom_std_mm: float = param(default=0.1, help="standard deviation of the measured POM, each axis, mm (at most 10: 100x the real tracker's 0.1 mm)", ge=0, le=10)


@params
class SteppingConfig:
    """How a step ends. ``settle`` (the project's): the hand settles after every action (at rest,
    or as the hardware profile's step_end says). ``fixed``: a fixed-rate command loop that does
    not wait for the hand -- each action gets one period, the servos following their targets
    after a latency with a first-order lag -- as the reference real-hand data was recorded
    (docs/sim.md, "Stepping like the reference data"); used for calibration."""

    mode: Literal["settle", "fixed"] = param(default="settle", help="settle: wait for the hand after each action; fixed: one period per action")
    period_ms: float = param(default=100.0, help="fixed: the command loop's period, ms (the reference data: about 100-110)", gt=0)
    latency_ms: float = param(default=30.0, help="fixed: command to servo motion (bus, servo loop), ms", ge=0)
    servo_tau_ms: float = param(default=100.0, help="fixed: the servos' first-order response time under load, ms", ge=0)


@params
class SimConfig:
    """configs/sim.yaml."""

    hand: HandConfig = param(default_factory=HandConfig, help="geometry")
    actuator: ActuatorConfig = param(default_factory=ActuatorConfig, help="servos and tendons")
    grasp: GraspConfig = param(default_factory=GraspConfig, help="the start grasp")
    physics: PhysicsConfig = param(default_factory=PhysicsConfig, help="MuJoCo settings")
    noise: NoiseConfig = param(default_factory=NoiseConfig, help="measurement noise (when the camera is not simulated)")
    profile: Literal["ideal", "hardware"] = param(
        default="ideal", help="ideal: the hand as designed; hardware: with the real hand's difficulties (effects)")
    effects: Effects = param(default_factory=Effects, help="the hardware profile's effects, each with its switch")
    events: tuple[Event, ...] = param(default=(), help="scripted disturbances (bumps, friction or spring changes) at given steps")
    stepping: SteppingConfig = param(default_factory=SteppingConfig, help="how a step ends: settle (the project's) or a fixed-rate loop")

    def __post_init__(self) -> None:
        if self.hand.palm_y_mm >= self.hand.grasp_y_mm:
            raise ParamError("hand", "palm_y_mm must be below grasp_y_mm")

    def on(self, effect: str) -> bool:
        """Does ``effect`` (a field of ``Effects``: camera, ..., step_end, sensing, ..., creep) apply in this run?"""
        return self.profile == "hardware" and getattr(self.effects, effect).enabled


def load_sim_config() -> SimConfig:
    """The shipped settings, configs/sim.yaml."""
    from selfid_cli.plants import registry
    return registry.get("sim").default_config()
