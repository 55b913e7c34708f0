"""The POM tracker: the AprilTag's centre in the camera frame, in mm (pupil-apriltags).

No hand-eye calibration: the POM is where the camera sees the tag (Sec. VI of the paper), the
tag's translation from pupil-apriltags' pose, averaged over a few fresh frames after each step.
A frame without exactly one good detection of the POM tag (right id, hamming <= max,
decision margin >= min) does not count; after ``max_retry_frames`` such frames the run stops
with "tag lost" -- a control is never executed without a fresh observation. ``frozen_frames``
byte-identical frames in a row stop it with "camera feed frozen": a live camera's sensor noise
makes every frame differ, so a repeated frame is a stalled driver or a dead feed, whose POM
would never move. The frames of each observation also give the tracker's noise (their spread
about their mean, robustly: ``motion.NoiseFloor``), from which ``motion_floor_mm`` says how far
the tag must move to have moved at all.

One detector per process and settings: ``detector()`` creates it once and keeps it, and
detections on one detector take turns (the C detector is not reentrant: two threads sharing it
would share its worker pool). At interpreter exit the detectors are made inert, not destroyed
(``_inert_at_exit``): pupil-apriltags 1.0.4's ``Detector.__del__`` frees the tag family before
the detector, whose destroy then reads and writes the freed family (``quick_decode_uninit``, a
use-after-free valgrind shows on every exit) -- the "corrupted size vs. prev_size" abort or
segfault a process sees now and then after its work is done (docs/architecture.md, "Tests").
The C library's own diagnostics ("more than one new minima found") are kept off the command's
output around each observation and detection (quiet.py).
"""

from __future__ import annotations

import atexit
import dataclasses
import threading
from typing import Protocol, runtime_checkable

import numpy as np

from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.hardware.camera import FrameSource
from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig
from selfid_cli.plants.hardware.motion import NoiseFloor
from selfid_cli.plants.hardware.quiet import c_output_silenced

_DETECTORS: dict = {}
_TURNS: dict = {}  # a lock per detector: one detection at a time on it
_CREATING = threading.Lock()
_EXITING = threading.Event()  # set at interpreter exit: the detectors are inert


def _key(cfg: TrackerConfig) -> tuple:
    return (cfg.family, cfg.threads, cfg.quad_decimate, cfg.refine_edges)


def detector(cfg: TrackerConfig):
    """The process's detector for this family and settings (created once, never destroyed)."""
    key = _key(cfg)
    with _CREATING:
        if key not in _DETECTORS:
            made = _create(cfg)
            if not _DETECTORS:  # the first: the exit hook, once
                atexit.register(_inert_at_exit)
            _DETECTORS[key] = made
            _TURNS[key] = threading.Lock()
    return _DETECTORS[key]


def _inert_at_exit() -> None:
    """Drop each detector's C pointer so that its ``__del__`` frees nothing (it destroys only a
    detector whose pointer is not None): the process's memory goes back to the OS with it."""
    _EXITING.set()
    for d in list(_DETECTORS.values()):
        d.tag_detector_ptr = None


def _create(cfg: TrackerConfig):
    try:
        from pupil_apriltags import Detector
    except ImportError:  # pragma: no cover - a dependency
        from selfid_cli.errors import UserError
        raise UserError("the tag tracker needs pupil-apriltags: pip install pupil-apriltags") from None
    return Detector(families=cfg.family, nthreads=cfg.threads, quad_decimate=cfg.quad_decimate,
                    refine_edges=int(cfg.refine_edges))


@dataclasses.dataclass(frozen=True)
class TagSighting:
    """One detection: centre in px (OpenCV's pixel convention), translation (mm) and rotation in
    the camera frame."""

    center_px: np.ndarray
    position_mm: np.ndarray
    rotation: np.ndarray


@runtime_checkable
class RegionSource(Protocol):
    """A frame source that can deliver just the part of the frame the tracker will look at
    (the simulated camera renders only that): ``read_region()`` returns the crop, (h, w) uint8,
    and the pixel of the full frame at its top-left corner (x0, y0)."""

    description: str

    def read_region(self) -> tuple[np.ndarray, tuple[int, int]]: ...


class TagTracker:
    def __init__(self, cfg: TrackerConfig, cam: CameraConfig, source: FrameSource | RegionSource):
        self.cfg = cfg
        self.cam = cam
        self.source = source
        self._maps = None
        dist = np.asarray(cam.distortion, dtype=float)
        if np.any(dist != 0):  # undistortion maps computed once, applied to every frame
            import cv2
            K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
            self._maps = cv2.initUndistortRectifyMap(K, dist, None, K, (cam.width, cam.height), cv2.CV_16SC2)
        self.detector = detector(cfg)
        self._turn = _TURNS[_key(cfg)]
        self._last: tuple[np.ndarray, tuple[int, int] | None] | None = None  # the frame read before
        self._repeats = 0  # frames in a row equal to it
        self._floor = NoiseFloor(cfg.frames_per_observation, cfg.min_motion_mm)

    def frame(self) -> tuple[np.ndarray, tuple[int, int] | None]:
        """The next frame from the source (a region and its origin, or a full frame and None),
        checked against the one before: ``frozen_frames`` identical ones in a row are a fault."""
        if isinstance(self.source, RegionSource):
            frame, origin = self.source.read_region()
        else:
            frame, origin = self.source.read(), None
        n = self.cfg.frozen_frames
        if n:
            last = self._last
            same = (last is not None and last[1] == origin and last[0].shape == frame.shape
                    and np.array_equal(last[0], frame))
            self._repeats = self._repeats + 1 if same else 1
            self._last = (frame.copy(), origin)  # a copy: a source may reuse its buffer
            if self._repeats >= n:
                raise PlantFault(f"camera feed frozen: {self._repeats} identical frames in a row from "
                                 f"{getattr(self.source, 'description', 'the camera')} (a live camera's noise makes "
                                 "every frame differ: check its cable and driver, and that no other program holds it)")
        return frame, origin

    def noise_mm(self) -> float | None:
        """The tracker's noise: one frame's POM about its observation's mean, image plane, one
        axis, mm (``NoiseFloor``: median/MAD, the first observations excluded; None: none yet)."""
        return self._floor.noise_mm()

    def motion_floor_mm(self) -> float:
        """The least distance between two observations that is not the tracker's noise: 4
        standard deviations of their difference, and at least ``min_motion_mm``."""
        return self._floor.floor_mm()

    def sight(self, frame: np.ndarray, origin: tuple[int, int] | None = None) -> TagSighting | None:
        """The POM tag in one frame, or None if it is absent or ambiguous.

        ``origin``: the frame is a crop of the camera's image whose top-left pixel is (x0, y0)
        (undistorted cameras only); positions come out in the full image's pixels."""
        x0, y0 = origin if origin is not None else (0, 0)
        if origin is not None:
            if self._maps is not None:
                raise PlantFault("a cropped frame cannot be undistorted: give full frames for a camera with distortion")
        elif frame.shape[:2] != (self.cam.height, self.cam.width):
            raise PlantFault(f"{getattr(self.source, 'description', 'camera')} delivers {frame.shape[1]}x{frame.shape[0]} "
                             f"frames, the intrinsics in camera: are for {self.cam.width}x{self.cam.height}")
        if self._maps is not None and origin is None:
            import cv2
            frame = cv2.remap(frame, self._maps[0], self._maps[1], cv2.INTER_LINEAR)
        # pupil-apriltags puts pixel centres at +0.5 from OpenCV's (NOTES.md): give it the
        # principal point in its convention, and report the centre in OpenCV's
        image = np.ascontiguousarray(frame, dtype=np.uint8)
        with self._turn, c_output_silenced():
            if _EXITING.is_set():  # an inert detector would hand the C library a NULL pointer
                raise PlantFault("the tag tracker is shut down: the process is exiting")
            dets = self.detector.detect(image, estimate_tag_pose=True, tag_size=self.cfg.tag_size_mm / 1000.0,
                                        camera_params=(self.cam.fx, self.cam.fy, self.cam.cx - x0 + 0.5,
                                                       self.cam.cy - y0 + 0.5))
        mine = [d for d in dets if d.tag_id == self.cfg.tag_id and d.hamming <= self.cfg.max_hamming
                and d.decision_margin >= self.cfg.min_decision_margin]
        if len(mine) != 1:
            return None  # absent, or two tags with the POM's id: ambiguous
        d = mine[0]
        shift = np.array([x0, y0], dtype=float) - 0.5
        return TagSighting(center_px=np.asarray(d.center, dtype=float) + shift,
                           position_mm=np.asarray(d.pose_t, dtype=float).ravel() * 1000.0,
                           rotation=np.asarray(d.pose_R, dtype=float))

    def pom(self) -> np.ndarray:
        """The POM (3,), mm, camera frame: mean over ``frames_per_observation`` fresh sightings."""
        got: list[np.ndarray] = []
        tried = 0
        fresh = getattr(self.source, "fresh", None)
        if fresh is not None:
            fresh()
        with c_output_silenced():  # once for the observation's frames (each sight's is then nested: cheap)
            while len(got) < self.cfg.frames_per_observation:
                if tried >= self.cfg.max_retry_frames + self.cfg.frames_per_observation:
                    raise PlantFault(f"tag lost: tag {self.cfg.tag_id} ({self.cfg.family}) seen in {len(got)} of "
                                     f"{tried} frames from {self.source.description}")
                tried += 1
                s = self.sight(*self.frame())
                if s is not None:
                    got.append(s.position_mm)
        self._floor.add(np.asarray(got)[:, :2])
        return np.mean(got, axis=0)
