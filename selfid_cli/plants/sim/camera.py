"""The simulated top camera: where it hangs, what it sees, and the real tracker measuring the POM.

World frame (MuJoCo): x across the fingers, y away from the palm, z up; mm here. The camera
hangs ``distance_mm`` above the tag's plane looking down, turned 180 degrees about the world's y
axis -- so its x is the world's -x, its y the world's y (away from the palm stays +y in the
image's frame) and its optical axis points down. With no hand-eye calibration its mounting is
off by a small rotation about each axis, a distance and a lateral error, drawn once per session
(``Rig.draw``). The POM is then measured as on the real hand: the tag is rendered at its pose
(tag36h11, anti-aliased, blurred, with exposure noise) and ``TagTracker`` -- the hardware
backend's own tracker -- finds it; positions come out in the camera frame, mm.

For speed the camera renders only the square the tracker looks at (``roi_px``), placed around
where the tag is; a real tracker looks around its last sighting and falls back to the whole
frame, which finds the tag at the same place. The tag image is rendered once per observation
(the hand is still) and each frame gets its own noise.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from selfid_cli.plants.hardware import tagrender
from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig
from selfid_cli.plants.hardware.tracker import TagTracker
from selfid_cli.plants.sim.profile import CalibrationEffect, CameraEffect

# nominal mounting: looking down, turned about the world's y axis (world -> camera)
_NOMINAL = np.diag([-1.0, 1.0, -1.0])
_FACE_UP = np.diag([1.0, -1.0, -1.0])


@dataclasses.dataclass(frozen=True)
class Rig:
    """Where the camera is: world -> camera rotation R (3, 3) and the camera's centre (3,), mm."""

    R: np.ndarray
    centre_mm: np.ndarray

    @classmethod
    def draw(cls, target_mm: np.ndarray, distance_mm: float, cal: CalibrationEffect | None,
             rng: np.random.Generator) -> Rig:
        """The camera above ``target_mm`` (the tag at the start grasp); with ``cal`` its mounting
        errors are drawn from ``rng`` (uniform in +- each magnitude)."""
        R, centre = _NOMINAL.copy(), np.array([target_mm[0], target_mm[1], target_mm[2] + distance_mm])
        if cal is not None:
            rx, ry = np.radians(rng.uniform(-cal.tilt_deg, cal.tilt_deg, 2))
            rz = math.radians(rng.uniform(-cal.yaw_deg, cal.yaw_deg))
            R = tagrender.rotation(rx, ry, rz) @ R
            centre = centre + np.r_[rng.uniform(-cal.offset_mm, cal.offset_mm, 2),
                                    rng.uniform(-cal.distance_mm, cal.distance_mm)]
        return cls(R, centre)

    def to_camera(self, p_world_mm: np.ndarray) -> np.ndarray:
        """A point in the camera frame, mm."""
        return self.R @ (np.asarray(p_world_mm, float) - self.centre_mm)


class SimCamera:
    """The camera and tracker of the hardware profile. ``measure(pom, yaw)`` -> POM in the
    camera frame (mm), or raises PlantFault ('tag lost') as the hardware backend does."""

    def __init__(self, eff: CameraEffect, rig: Rig, rng: np.random.Generator, tag_id: int = 0):
        self.eff, self.rig, self.rng = eff, rig, rng
        self.cam = CameraConfig(width=eff.width, height=eff.height, fx=eff.fx, fy=eff.fx,
                                cx=eff.width / 2.0, cy=eff.height / 2.0)
        self.K = np.array([[eff.fx, 0.0, self.cam.cx], [0.0, eff.fx, self.cam.cy], [0.0, 0.0, 1.0]])
        self.tracker = TagTracker(
            TrackerConfig(tag_id=tag_id, tag_size_mm=eff.tag_size_mm, frames_per_observation=eff.frames_per_observation,
                          max_retry_frames=eff.max_retry_frames, min_decision_margin=eff.min_decision_margin,
                          quad_decimate=eff.quad_decimate, frozen_frames=0),  # noise-free renders repeat
            self.cam, _RegionFrames(self))
        self._clean: np.ndarray | None = None
        self._origin = (0, 0)
        self.frames = 0      # frames exposed
        self.sightings = 0   # frames in which the tracker found the tag

    def measure(self, pom_world_mm: np.ndarray, yaw_rad: float) -> np.ndarray:
        """The tracker's POM for a tag centred on ``pom_world_mm`` turned by ``yaw_rad``."""
        # the tag's own frame (pupil-apriltags: x right, y down, z into the tag) faces the camera:
        # its z is the world's down
        R_tag = self.rig.R @ tagrender.rotation(0.0, 0.0, yaw_rad) @ _FACE_UP
        t = self.rig.to_camera(pom_world_mm) / 1000.0
        centre = tagrender.project(self.K, np.eye(3), np.zeros(3), t[None, :])[0]
        half = self.eff.roi_px // 2
        x0 = int(np.clip(round(centre[0]) - half, 0, self.eff.width - self.eff.roi_px))
        y0 = int(np.clip(round(centre[1]) - half, 0, self.eff.height - self.eff.roi_px))
        K = self.K.copy()
        K[0, 2] -= x0
        K[1, 2] -= y0
        size = self.eff.roi_px
        self._origin = (x0, y0)
        self._clean = tagrender.render(0, self.eff.tag_size_mm / 1000.0, K, R_tag, t, size, size, background=200,
                                       supersample=self.eff.supersample, blur_px=self.eff.blur_px).astype(np.float32)
        if self.eff.contrast < 1.0:  # uneven light: the black square greys toward the background
            self._clean = 255.0 - (255.0 - self._clean) * self.eff.contrast
        z = self.tracker.pom()
        self.sightings += self.eff.frames_per_observation
        return z

    def frame(self) -> tuple[np.ndarray, tuple[int, int]]:
        """One exposure of the current view: the clean render plus this frame's noise."""
        assert self._clean is not None
        self.frames += 1
        img = self._clean
        if self.eff.noise_std > 0:
            img = img + self.eff.noise_std * self.rng.standard_normal(img.shape, dtype=np.float32)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8), self._origin


class _RegionFrames:
    """The camera as the tracker's frame source (``RegionSource``)."""

    description = "simulated camera"

    def __init__(self, camera: SimCamera):
        self.camera = camera

    def read_region(self) -> tuple[np.ndarray, tuple[int, int]]:
        return self.camera.frame()

    def read(self) -> np.ndarray:  # the FrameSource protocol; the tracker uses read_region
        raise NotImplementedError("the simulated camera delivers regions (read_region)")

    def close(self) -> None:
        pass
