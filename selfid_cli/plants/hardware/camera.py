"""Frame sources for the POM tracker: a camera (index or device path), a video file, or a folder
of images. Frames come out as 8-bit grayscale; opencv-python-headless does the capture."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.hardware.config import CameraConfig

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm")


def _cv2():
    try:
        import cv2
    except ImportError:  # pragma: no cover - a dependency
        from selfid_cli.errors import UserError
        raise UserError("the camera needs OpenCV: pip install opencv-python-headless") from None
    return cv2


class FrameSource(Protocol):
    description: str

    def read(self) -> np.ndarray:
        """The next frame, (H, W) uint8. Raises PlantFault when no frame can be had."""
        ...

    def fresh(self) -> None:
        """Drop whatever the source buffered: the next read is exposed after this call."""
        ...

    def close(self) -> None: ...


class VideoSource:
    """A camera (index or /dev/videoN) or a video file through cv2.VideoCapture."""

    def __init__(self, cfg: CameraConfig):
        cv2 = _cv2()
        src = cfg.source
        target: int | str = int(src) if src.isdigit() else src
        is_camera = isinstance(target, int) or src.startswith("/dev/")
        self.cap = cv2.VideoCapture(target)
        if not self.cap.isOpened():
            from selfid_cli.errors import UserError
            raise UserError(f"cannot open camera source {src!r} (camera.source: an index, /dev/videoN, a video file "
                            "or an image folder)")
        if is_camera:
            self.cap.set(cv2.CAP_PROP_FRAME_WIDTH, cfg.width)
            self.cap.set(cv2.CAP_PROP_FRAME_HEIGHT, cfg.height)
            self.cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # keep the freshest frame, not a stale queue
        self.description = f"{'camera' if is_camera else 'video'} {src}"
        self.flush_frames = cfg.flush_frames if is_camera else 0
        for _ in range(cfg.warmup_frames if is_camera else 0):
            self.cap.read()

    def fresh(self) -> None:
        # CAP_PROP_BUFFERSIZE is only a hint: V4L2 may still hold frames exposed during the motion
        for _ in range(self.flush_frames):
            self.cap.grab()

    def read(self) -> np.ndarray:
        cv2 = _cv2()
        ok, frame = self.cap.read()
        if not ok or frame is None:
            raise PlantFault(f"{self.description}: no frame (camera unplugged, or the end of the video)")
        return frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)

    def close(self) -> None:
        self.cap.release()


class FolderSource:
    """The images of a folder in name order, one per read (a recorded session, or test frames)."""

    def __init__(self, cfg: CameraConfig):
        folder = Path(cfg.source)
        self.files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            from selfid_cli.errors import UserError
            raise UserError(f"camera source {folder}: no images ({', '.join(IMAGE_SUFFIXES)}) in the folder")
        self.i = 0
        self.description = f"image folder {folder} ({len(self.files)} images)"

    def fresh(self) -> None:
        pass  # a recording has no stale buffer

    def read(self) -> np.ndarray:
        cv2 = _cv2()
        if self.i >= len(self.files):
            raise PlantFault(f"{self.description}: no more images")
        img = cv2.imread(str(self.files[self.i]), cv2.IMREAD_GRAYSCALE)
        self.i += 1
        if img is None:
            raise PlantFault(f"{self.files[self.i - 1]}: not a readable image")
        return img

    def close(self) -> None:
        pass


def open_source(cfg: CameraConfig) -> FrameSource:
    """The frame source named by ``camera.source``."""
    p = Path(cfg.source)
    if p.is_dir():
        return FolderSource(cfg)
    return VideoSource(cfg)

