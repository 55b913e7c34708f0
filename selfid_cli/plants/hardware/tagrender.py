"""Render real tag36h11 images at known poses, for tests and for trying the tracker offline
(``selfid hardware emulate --frames-dir`` writes a folder of them for ``camera.source``).

OpenCV's DICT_APRILTAG_36h11 markers are the official tags turned 180 degrees (NOTES.md), so
the image is turned back before use. The tag (its black square of edge ``size_m``) lies in the
plane z = 0 of its own frame, centred on the origin; a pose (R, t) puts it in the camera frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from selfid_cli.plants.hardware.config import CameraConfig


def tag_image(tag_id: int, cells_px: int = 20) -> np.ndarray:
    """The official tag36h11 black square (8 x 8 cells: border + 6 x 6 data), uint8."""
    import cv2
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    img = cv2.aruco.generateImageMarker(dictionary, tag_id, 8 * cells_px, borderBits=1)
    return np.ascontiguousarray(np.rot90(img, 2))


def project(K: np.ndarray, R: np.ndarray, t: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Pinhole projection of points (n, 3) in the tag frame, metres -> pixels (n, 2)."""
    cam = pts @ R.T + t
    uv = cam @ K.T
    return uv[:, :2] / uv[:, 2:3]


def render(tag_id: int, size_m: float, K: np.ndarray, R: np.ndarray, t: np.ndarray, width: int, height: int,
           background: int = 170, noise_std: float = 0.0, blur_px: float = 0.0,
           rng: np.random.Generator | None = None, supersample: int = 4) -> np.ndarray:
    """A grayscale frame of the tag at pose (R, t) on a plain background with a white margin.

    Rendered at ``supersample`` times the resolution and averaged down (INTER_AREA), so the
    edges are anti-aliased as a camera's pixels would integrate them. Pixel centres at integer
    coordinates (OpenCV's convention).
    """
    import cv2
    if supersample > 1:
        ss = supersample
        Ks = K.astype(float).copy()
        Ks[0, 0] *= ss
        Ks[1, 1] *= ss
        Ks[0, 2] = (K[0, 2] + 0.5) * ss - 0.5
        Ks[1, 2] = (K[1, 2] + 0.5) * ss - 0.5
        big = render(tag_id, size_m, Ks, R, t, width * ss, height * ss, background, supersample=1)
        out = cv2.resize(big, (width, height), interpolation=cv2.INTER_AREA).astype(float)
        if blur_px > 0:
            out = cv2.GaussianBlur(out, (0, 0), blur_px)
        if noise_std > 0:
            out = out + (rng or np.random.default_rng(0)).normal(0, noise_std, out.shape)
        return np.clip(np.round(out), 0, 255).astype(np.uint8)
    img = tag_image(tag_id)
    n = img.shape[0]
    # a white margin of one cell around the black square, as printed tags have
    cell = n // 8
    pad = np.full((n + 2 * cell, n + 2 * cell), 255, np.uint8)
    pad[cell:cell + n, cell:cell + n] = img
    m = pad.shape[0]
    half = size_m / 2 * (m / n)
    # pixel centres of the padded image span [-0.5, m - 0.5]; its outer edge is +-half in the tag plane
    src = np.array([[-0.5, -0.5], [m - 0.5, -0.5], [m - 0.5, m - 0.5], [-0.5, m - 0.5]], dtype=np.float32)
    # image x to the right, y down, as the tag's own frame in pupil-apriltags (x right, y down, z away)
    obj = np.array([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]])
    dst = project(K, R, t, obj).astype(np.float32)
    H = cv2.getPerspectiveTransform(src, dst)
    frame = np.full((height, width), background, np.uint8)
    warped = cv2.warpPerspective(pad, H, (width, height), flags=cv2.INTER_LINEAR, borderValue=0)
    mask = cv2.warpPerspective(np.full_like(pad, 255), H, (width, height), flags=cv2.INTER_LINEAR, borderValue=0)
    alpha = mask.astype(float) / 255.0
    out = frame * (1 - alpha) + warped * alpha
    if blur_px > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur_px)
    if noise_std > 0:
        out = out + (rng or np.random.default_rng(0)).normal(0, noise_std, out.shape)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def rotation(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), radians."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def write_frames(folder: str | Path, count: int, camera: CameraConfig, tag_id: int, size_mm: float) -> Path:
    """Write ``count`` PNG frames of tag ``tag_id`` (black square ``size_mm``) at about 0.3 m,
    moving by a few mm and turning slightly from frame to frame, as seen by an undistorted
    pinhole camera with ``camera``'s size and intrinsics: a folder for ``camera.source``."""
    import cv2
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    K = np.array([[camera.fx, 0, camera.cx], [0, camera.fy, camera.cy], [0, 0, 1.0]])
    rng = np.random.default_rng(0)
    for i in range(count):
        t = np.array([0.004 * np.sin(i / 5), 0.003 * np.cos(i / 7), 0.3])
        img = render(tag_id, size_mm / 1000, K, rotation(0.05, -0.04, 0.1 + 0.01 * i), t,
                     camera.width, camera.height, noise_std=1.5, rng=rng)
        cv2.imwrite(str(out / f"frame{i:04d}.png"), img)
    return out
