"""Settings of the simulated hand's ``hardware`` profile: the real Model O's difficulties, each
one physical effect with its own switch and magnitudes, and scripted disturbances.

``sim.profile: ideal`` (the default) turns every effect off, whatever its switch says, so the
ideal hand stays exactly as it was; ``sim.profile: hardware`` applies each effect whose
``enabled`` is true. Sources and the reasoning behind each magnitude: docs/sim.md, "The hardware
profile". Units are in the field names.
"""

from __future__ import annotations

import dataclasses

from selfid_cli.core.params import ParamError, param, params


@params
class CameraEffect:
    """1. The camera in the loop: the object's tag is rendered where the simulated object puts it,
    as a camera above the hand sees it, and the hardware backend's own AprilTag tracker measures
    the POM on the frame (noise, pose dependence, quantization and failed detections included)."""

    enabled: bool = param(default=True, help="measure the POM with the rendered camera and the tracker (else Gaussian noise)")
    width: int = param(default=1024, help="image width, px (the paper's camera: 1024 x 512) (at most 8192: an 8K camera)", gt=0, le=8192)
    height: int = param(default=512, help="image height, px (at most 8192: an 8K camera)", gt=0, le=8192)
    fx: float = param(default=760.0, help="focal length, px (a 68 degree horizontal field of view at 1024 px) (at most 100000: a 0.6 degree field of view)", gt=0, le=100000)
    distance_mm: float = param(default=350.0, help="camera to the tag's plane along the optical axis, mm (at most 5000: a camera over a hand)", gt=0, le=5000)
    tag_size_mm: float = param(default=25.0, help="edge of the tag's black square, mm (at most 200: a tag on an object in a hand)", gt=0, le=200)
    noise_std: float = param(default=3.0, help="exposure (read and shot) noise per pixel, gray levels of 255 (at most 255: the gray range)", ge=0, le=255)
    blur_px: float = param(default=0.8, help="optical blur, Gaussian sigma in px (at most 100: a frame's blur)", ge=0, le=100)
    contrast: float = param(default=0.8, help="tag contrast: 1 is black on white, less under uneven light", gt=0, le=1)
    supersample: int = param(default=2, help="render at this many times the resolution and average down (pixel integration) (at most 8: 64 renders a frame)", ge=1, le=8)
    roi_px: int = param(default=96, help="the tracker looks at a square of this size around its last sighting, px (at most 8192: a frame)", ge=32, le=8192)
    frames_per_observation: int = param(default=3, help="POM = mean over this many frames after each step (at most 1000: frames a step)", ge=1, le=1000)
    max_retry_frames: int = param(default=10, help="frames without a detection before 'tag lost' stops the run (at most 10000: frames a step)", ge=1, le=10000)
    quad_decimate: float = param(default=2.0, help="the tracker's pupil-apriltags quad_decimate (at most 64: pupil-apriltags' decimation)", ge=1, le=64)
    min_decision_margin: float = param(default=20.0, help="detections with a lower decision margin are ignored (at most 10000: any detection)", ge=0, le=10000)


@params
class CalibrationEffect:
    """2. No hand-eye calibration: the camera is mounted a little off, differently in every
    session (drawn from the session's seed), and the POM is measured in its frame."""

    enabled: bool = param(default=True, help="mount the camera with a random error (else exactly above, aligned)")
    tilt_deg: float = param(default=3.0, help="rotation error about the camera's x and y axes, each uniform in +-, degrees (at most 90: a camera looking at the hand)", ge=0, le=90)
    yaw_deg: float = param(default=5.0, help="rotation error about the optical axis, uniform in +-, degrees (at most 180: a half turn)", ge=0, le=180)
    distance_mm: float = param(default=20.0, help="working-distance error, uniform in +-, mm (at most 5000: a camera over a hand)", ge=0, le=5000)
    offset_mm: float = param(default=15.0, help="where the optical axis meets the hand, each axis uniform in +-, mm (at most 500: a hand's size)", ge=0, le=500)


@params
class ServoEffect:
    """3. The XM430 servo: gear backlash, and the deadband of its position loop (the motor stops
    where the loop's current no longer overcomes static friction, short of the goal in the
    direction it came from). The steady-state error under tendon load (load / stiffness) is in
    both profiles: it is part of actuator.stiffness_N_per_mm."""

    enabled: bool = param(default=True, help="spool positions lag their targets on every reversal")
    backlash_units: float = param(default=0.25, help="gear backlash at the horn, degrees (= action units); XM430 e-Manual: 15 arcmin (at most 90: a quarter turn)", ge=0, le=90)
    deadband_units: float = param(default=0.2, help="position-loop deadband, +- degrees around the goal (at most 90: a quarter turn)", ge=0, le=90)


@params
class FrictionEffect:
    """4. Coulomb friction along the tendon path (pulleys, pins) and in the finger joints: a
    finger's position depends on the direction it came from (hysteresis)."""

    enabled: bool = param(default=True, help="add tendon and joint friction")
    tendon_N: float = param(default=1.0, help="friction along one finger's tendon, N (coupled fingers: times their number) (at most 1000: a servo's force)", ge=0, le=1000)
    joint_Nm: float = param(default=0.004, help="friction in each joint, N m (coupled fingers: times their number) (at most 100: a servo's torque)", ge=0, le=100)


@params
class RegraspEffect:
    """5. A new grasp each run: a person hands the object in a little differently every time."""

    enabled: bool = param(default=True, help="vary placement, orientation and squeeze per run (seeded)")
    offset_mm: float = param(default=3.0, help="where the object is handed in, each axis uniform in +-, mm (at most 500: a hand's size)", ge=0, le=500)
    angle_deg: float = param(default=10.0, help="its orientation, uniform in +-, degrees (at most 180: a half turn)", ge=0, le=180)
    preload_units: float = param(default=8.0, help="squeeze after contact, uniform in +- around grasp.preload_units, action units (at most 1000: the target range)", ge=0, le=1000)


@params
class StepEndEffect:
    """7. How a step ends on the hand: as the hardware backend ends it, when no servo reports
    Moving (its speed under the Moving Threshold, and its motion profile done), then the camera's
    frames of the observation; whatever still creeps is left creeping. Without it a step ends
    when every joint and the object are at rest (the ideal profile's rule), which friction's creep
    keeps from happening for up to the settle cap."""

    enabled: bool = param(default=True, help="end a step when the servos stop moving, then the camera's frames (else: at rest)")
    moving_threshold_rpm: float = param(
        default=2.29, help="a servo reports Moving above this speed, rev/min (XM430 Moving Threshold: 10 x 0.229, the default)", gt=0)
    profile_velocity_rpm: float = param(
        default=30.0, help="the servos' motion-profile speed, rev/min (the hardware backend's profile_velocity_rpm)", gt=0)
    frames_ms: float = param(default=100.0, help="time from the servos' stop to the observation, ms (3 frames at 30 Hz) (at most 100000: 100 s a step)", ge=0, le=100000)


@params
class SensingEffect:
    """8. Sensing noise as a real tracker gives it, added to the camera's POM: white noise per
    observation (motion blur, rolling shutter, flicker, the tag's print: what the rendered camera
    lacks) and a part that wanders from step to step (vibration of the mount, slow light
    changes), an AR(1) process with the given correlation time."""

    enabled: bool = param(default=False, help="add a real camera's sensing noise to the POM (off in the hardware profile)")
    white_mm: float = param(default=0.03, help="white noise per axis, standard deviation, mm (real tracking at rest: 0.02-0.04)", ge=0)
    wander_mm: float = param(default=0.0, help="the wandering part's standard deviation per axis, mm", ge=0)
    wander_steps: float = param(default=10.0, help="its correlation time, steps", gt=0)


@params
class TensionFrictionEffect:
    """9. Hysteresis that partly returns: friction along the tendon that grows with its tension
    (the capstan effect over the routing pins and pulleys: friction = (e^(mu theta) - 1) x
    tension), and compliant finger pads (softer contacts) that store and give back part of a
    motion; together they replace the fixed friction's all-or-nothing stick."""

    enabled: bool = param(default=False, help="tendon friction grows with tension; softer pads (off in the hardware profile)")
    tension_fraction: float = param(
        default=0.05, help="tendon friction per newton of tension (capstan e^(mu theta) - 1, lumped), N/N", ge=0, le=1)
    pad_timeconst_s: float = param(default=0.004, help="finger pads' contact time constant (MuJoCo solref; 0.004 is the ideal hand's), s", gt=0)


@params
class StickSlipEffect:
    """10. Stick-slip: the contacts' breakaway friction varies from step to step (random), and
    rarely the object slips: it jumps along the pads, the way it last moved along them, and the
    grasp catches it where it lands."""

    enabled: bool = param(default=False, help="random breakaway friction and rare slips (off in the hardware profile)")
    breakaway_spread: float = param(default=0.1, help="the object's friction coefficient, log-normal spread per step", ge=0)
    slip_per_step: float = param(default=0.002, help="probability of a slip per step", ge=0, le=1)
    slip_mm: float = param(default=1.5, help="mean length of a slip (exponential), mm", ge=0)


@params
class CreepEffect:
    """11. Creep and drift: the tendon line and the pads creep under load, so a held control's
    fingers slowly give way (load-proportional), and the servos hunt by a tick or so."""

    enabled: bool = param(default=False, help="tendons creep under load; servos hunt (off in the hardware profile)")
    rate_mm_per_min: float = param(default=0.05, help="tendon creep at 30 N of tension, mm of tendon per minute", ge=0)
    hunting_units: float = param(default=0.0, help="random walk of the spools per step, standard deviation, action units", ge=0)


@params
class Effects:
    """The effects of the hardware profile (each applies only with ``sim.profile: hardware``)."""

    camera: CameraEffect = param(default_factory=CameraEffect, help="1. the camera and tracker in the loop")
    calibration: CalibrationEffect = param(default_factory=CalibrationEffect, help="2. no hand-eye calibration")
    servo: ServoEffect = param(default_factory=ServoEffect, help="3. backlash and deadband of the servos")
    friction: FrictionEffect = param(default_factory=FrictionEffect, help="4. tendon and joint friction")
    regrasp: RegraspEffect = param(default_factory=RegraspEffect, help="5. a new grasp each run")
    step_end: StepEndEffect = param(default_factory=StepEndEffect, help="7. a step ends as on the hand: the servos stop, the camera looks")
    sensing: SensingEffect = param(default_factory=SensingEffect, help="8. a real camera's sensing noise")
    tension_friction: TensionFrictionEffect = param(default_factory=TensionFrictionEffect, help="9. friction growing with tension, soft pads")
    stick_slip: StickSlipEffect = param(default_factory=StickSlipEffect, help="10. random breakaway and rare slips")
    creep: CreepEffect = param(default_factory=CreepEffect, help="11. tendon creep and servo hunting")


# the effects' names, in their order (effect 6, scripted events, is ``sim.events``, not a switch)
EFFECT_NAMES = tuple(f.name for f in dataclasses.fields(Effects))


@params
class Bump:
    """The object knocked: displaced in the plane and turned, in one step, then the hand settles."""

    dx_mm: float = param(default=0.0, help="displacement across the fingers, mm")
    dy_mm: float = param(default=0.0, help="displacement away from the palm, mm")
    dtheta_deg: float = param(default=0.0, help="rotation about the vertical, degrees")


@params
class Event:
    """A scripted disturbance (6.): at the plant's ``at_step``-th action of the run, after it
    settled, one of: a bump, a friction change of the object (scale of its friction
    coefficient: a slippery object), or weaker finger springs (scale of their stiffness)."""

    at_step: int = param(help="the action of the run (1 = the first) after which it happens", ge=1)
    bump: Bump | None = param(default=None, help="knock the object")
    friction_scale: float | None = param(default=None, help="multiply the object's friction coefficient", gt=0)
    spring_scale: float | None = param(default=None, help="multiply the stiffness of every finger spring", gt=0)

    def __post_init__(self) -> None:
        given = [k for k in ("bump", "friction_scale", "spring_scale") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ParamError("bump", f"give exactly one of bump, friction_scale, spring_scale (got {', '.join(given) or 'none'})")
