"""configs/model_o.yaml: the real hand's servos, camera and tag tracker, field by field.

Units: servo positions as the lab's openhand_node does it -- a motor's travel is the calibrated
range [min, max], fractions of the encoder's full range; an "amount" a in [0, 1] of that travel
becomes goal = max_position * (min + a (max - min)), mirrored (1 - ...) for direction -1. One
action unit is ``degrees_per_unit`` degrees of servo rotation (1 by default, as in the simulator).
"""

from __future__ import annotations

from typing import Literal

from selfid_cli.core.params import ParamError, param, params

BAUD_RATES = (9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000)  # XM430 rates dynamixel-sdk accepts


@params
class MotorConfig:
    id: int = param(help="Dynamixel ID", ge=0, le=252)
    role: Literal["finger_right", "finger_left", "thumb", "abduction"] = param(help="which joint of the Model O")
    control: int | None = param(help="control it follows (0, 1, ...: the Model O's 0 the coupled fingers, 1 the thumb), null held fixed", ge=0, le=15)
    direction: Literal[1, -1] = param(default=1, help="1: a larger amount turns the horn the way that closes the finger; -1 mirrored")
    min: float = param(default=0.0, help="calibrated lower end of travel (open), fraction of the encoder range", ge=0, le=1)
    max: float = param(default=0.7, help="calibrated upper end of travel (closed), fraction of the encoder range", ge=0, le=1)
    hold: float = param(default=0.0, help="amount (0..1 of travel) held by a motor with control null (the abduction)", ge=0, le=1)

    def __post_init__(self):
        if not self.min < self.max:
            raise ParamError("max", f"must be above min ({self.min})")


@params
class ServoConfig:
    port: str = param(default="/dev/ttyUSB0", help="serial port of the U2D2 (or any Dynamixel adapter)")
    baud: int = param(default=57600, help="baud rate set in every servo (factory: 57600)")
    # float choices are outside PEP 586 (mypy: valid-type), but params checks a value against them at run time
    protocol: Literal[1.0, 2.0] = param(default=2.0, help="2.0 for XM430, 1.0 for MX-28 / RX-28")  # type: ignore[valid-type]
    model: Literal["xm430", "mx28", "rx28"] = param(default="xm430", help="servo family: its control table and limits")
    motors: tuple[MotorConfig, ...] = param(default_factory=tuple, help="the motors, with their roles")
    force_limit: float = param(default=0.4, help="current (XM) or torque (MX/RX) limit, fraction of stall", gt=0, le=1)
    profile_velocity_rpm: float = param(default=30.0, help="servo speed limit while moving to a goal, rev/min (XM: Profile Velocity)", gt=0)
    approach_rpm: float = param(default=5.0, help="speed of the first move of a servo found outside its calibrated travel at start (to the travel's end, with a warning), rev/min", gt=0)
    degrees_per_unit: float = param(default=1.0, help="one action unit is this many degrees of servo rotation (at most 36: 10 units a turn)", gt=0, le=36)
    max_step_units: float = param(default=8.0, help="largest increment of a control per step, action units (larger requests are clipped; at most 90)", gt=0, le=90)
    grasp_floor: float = param(
        default=0.0, help="stop the run (status grasp_weak) when, after a step, the servos of a control load less than this "
        "fraction of force_limit: the grasp is weakening (0: never; `selfid hardware check --jog` shows the loads a grasp "
        "holds with)", ge=0, le=1)
    start: Literal["close", "present"] = param(
        default="close", help="start grasp: 'close' moves to start_units while the user holds the object in place; 'present' keeps where the servos are")
    start_units: tuple[float, ...] = param(default=(60.0, 60.0), help="control targets of the start grasp, one per control, action units from the open end", ge=0)
    close_time_s: float = param(default=3.0, help="time given to the 'close' start grasp", ge=0)
    settle_timeout_s: float = param(default=2.0, help="a step ends when no servo reports moving, or after this long", gt=0)
    poll_interval_s: float = param(default=0.01, help="how often the moving flags are read while settling", gt=0)

    def __post_init__(self):
        if self.baud not in BAUD_RATES:
            raise ParamError("baud", f"{self.baud} is not a Dynamixel baud rate ({', '.join(map(str, BAUD_RATES))})")
        ids = [m.id for m in self.motors]
        if len(set(ids)) != len(ids):
            raise ParamError("motors", f"motor ids must be unique, got {ids}")
        controls = {m.control for m in self.motors if m.control is not None}
        for c in range(max(controls, default=-1) + 1):
            if c not in controls:
                raise ParamError("motors", f"no motor follows control {c} (controls are numbered 0, 1, ... with none left out)")
        if not controls:
            raise ParamError("motors", "no motor follows a control")
        if len(self.start_units) != len(controls):
            raise ParamError("start_units", f"one per control: {len(controls)} controls, {len(self.start_units)} given")
        if (self.model == "xm430") != (self.protocol == 2.0):
            raise ParamError("protocol", f"{self.model} servos use Protocol {'2.0' if self.model == 'xm430' else '1.0'}")

    @property
    def control_count(self) -> int:
        """C, the number of controls: the motors follow controls 0 .. C - 1."""
        return 1 + max(m.control for m in self.motors if m.control is not None)


@params
class CameraConfig:
    source: str = param(default="0", help="camera index (0), device path (/dev/video0), video file, or a folder of images")
    width: int = param(default=1024, help="frame width requested from the camera, px", gt=0)
    height: int = param(default=512, help="frame height, px", gt=0)
    fx: float = param(default=800.0, help="focal length x, px (from calibration)", gt=0)
    fy: float = param(default=800.0, help="focal length y, px", gt=0)
    cx: float = param(default=512.0, help="principal point x, px")
    cy: float = param(default=256.0, help="principal point y, px")
    distortion: tuple[float, ...] = param(default=(0.0, 0.0, 0.0, 0.0, 0.0), help="OpenCV distortion k1 k2 p1 p2 [k3]; frames are undistorted first")
    warmup_frames: int = param(default=5, help="frames dropped after opening (auto exposure)", ge=0)
    flush_frames: int = param(default=2, help="frames dropped after each step, so no frame exposed before the motion ended is used (cameras only)", ge=0)


@params
class TrackerConfig:
    family: str = param(default="tag36h11", help="AprilTag family")
    tag_id: int = param(default=0, help="id of the tag on the object: its centre is the POM", ge=0)
    tag_size_mm: float = param(default=30.0, help="edge of the tag's black square, mm (at most 200: on an object the hand holds)", gt=0, le=200)
    frames_per_observation: int = param(default=5, help="POM = mean over this many frames after each step (at most 1000)", ge=1, le=1000)
    max_retry_frames: int = param(default=30, help="frames to try before 'tag lost' stops the run (at most 10^4)", ge=1, le=10_000)
    max_hamming: int = param(default=0, help="bit errors accepted in a detection", ge=0)
    min_decision_margin: float = param(default=20.0, help="detections with a lower decision margin are ambiguous and ignored", ge=0)
    quad_decimate: float = param(default=1.0, help="pupil-apriltags quad_decimate: 2 loses the small tags and the corners' "
                                 "precision on the reference images (docs/hardware.md, 'Tracker settings'); faster", ge=1)
    refine_edges: bool = param(default=True, help="pupil-apriltags refine_edges: on, the more precise on known poses, and a "
                               "still tag's detections do not snap between positions (docs/hardware.md)")
    threads: int = param(default=1, help="detector threads", ge=1)
    frozen_frames: int = param(default=3, help="this many byte-identical frames in a row stop the run, 'camera feed frozen' "
                               "(a live sensor's noise makes every frame differ; 0: never)", ge=0)
    min_motion_mm: float = param(default=0.05, help="the least the tag must move (image plane) to count as moving with the "
                                 "servos; the floor is also 4 standard deviations of the tracker's measured noise", ge=0)
    motion_check_units: float = param(default=20.0, help="once the controls have moved this far in all from the start of "
                                      "a run (action units, path length) while the tag has not moved by that floor, the run "
                                      "stops: the tag is not moving with the servos (0: never)", ge=0)
    motion_check_actions: int = param(default=4, help="after the tag's first motion, this many actions in a row that should "
                                      "each have moved it by 3.5 times that floor (its measured motion per unit of action x "
                                      "the action) while it moved less than the floor stop the run, at any time of the run: "
                                      "a tag come loose, an object pinned (0: never)", ge=0)

    def __post_init__(self):
        if self.frozen_frames == 1:
            raise ParamError("frozen_frames", "must be 0 (off) or at least 2 (a frame always equals itself)")


@params
class HardwareConfig:
    servos: ServoConfig = param(default_factory=ServoConfig, help="Dynamixel bus and motors")
    camera: CameraConfig = param(default_factory=CameraConfig, help="the top camera")
    tracker: TrackerConfig = param(default_factory=TrackerConfig, help="the AprilTag POM tracker")


def load_hardware_config(name_or_path: str) -> HardwareConfig:
    from selfid_cli.config.resources import resolve
    from selfid_cli.config.typedyaml import build, load_yaml
    path = resolve("configs", name_or_path)
    return build(HardwareConfig, load_yaml(path))
