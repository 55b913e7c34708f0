"""What keeping the AprilTag library's diagnostics off the output costs the tracker.

The tracker wraps each observation, and each detection in it, in ``quiet.c_output_silenced()``
(fds 1 and 2 pointed at scratch files, libc flushed, pointed back; a nested use only counts).
Measured: the wrapper alone, outermost and nested; ``TagTracker.sight`` (one detection, its own
window) and ``TagTracker.pom`` (the hardware profile's observation: 3 frames of a 96 px region,
one window) with and without it, interleaved in blocks so the machine's load falls on both alike;
and a full 1024 x 512 frame of the real hand's camera. Medians.

    .venv/bin/python benchmarks/tracker_quiet.py [--calls 2000]
"""

from __future__ import annotations

import argparse
import contextlib
import time

import numpy as np

from selfid_cli.plants.hardware import quiet, tagrender, tracker
from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig


def _median_us(fn, calls: int) -> float:
    times = np.empty(calls)
    for i in range(calls):
        t0 = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - t0
    return float(np.median(times)) * 1e6


def _enter_exit() -> None:
    with quiet.c_output_silenced():
        pass


class _Region:
    """The hardware profile's view as a region source: a 25 mm tag at 350 mm, fx 760, a 96 px
    region, each frame with its own noise (3 gray levels)."""

    description = "rendered region"

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)
        K = np.array([[760.0, 0, 48.0], [0, 760.0, 48.0], [0, 0, 1.0]])
        self.clean = tagrender.render(0, 0.025, K, tagrender.rotation(0.02, -0.01, 0.3), np.array([0.0, 0.0, 0.35]),
                                      96, 96, background=200, blur_px=0.8).astype(np.float32)

    def read_region(self):
        img = self.clean + 3.0 * self.rng.standard_normal(self.clean.shape, dtype=np.float32)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8), (464, 208)


def _compare(name: str, fn, calls: int, per: int = 1, blocks: int = 20) -> None:
    """Blocks of calls with and without the wrapper, alternating; the median of the blocks'
    differences (a load that drifts during the measurement falls on both of a pair alike)."""
    real = tracker.c_output_silenced
    with_q, without = [], []
    try:
        for _ in range(blocks):
            tracker.c_output_silenced = real
            with_q.append(_median_us(fn, max(1, calls // blocks)))
            tracker.c_output_silenced = contextlib.nullcontext
            without.append(_median_us(fn, max(1, calls // blocks)))
    finally:
        tracker.c_output_silenced = real
    d = np.array(with_q) - np.array(without)
    wo, diff, q1, q3 = float(np.median(without)), float(np.median(d)), *np.percentile(d, [25, 75])
    print(f"{name}: {wo:.0f} us without; with: {diff:+.1f} us (quartiles {q1:+.0f}..{q3:+.0f}), "
          f"{100 * diff / wo:+.1f} %, {diff / per:+.1f} us per detection")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args()
    print(f"the wrapper alone: {_median_us(_enter_exit, args.calls):.1f} us outermost", end="")
    with quiet.c_output_silenced():
        print(f", {_median_us(_enter_exit, args.calls):.1f} us nested (median of {args.calls})")
    cam = CameraConfig(width=1024, height=512, fx=800.0, fy=800.0, cx=512.0, cy=256.0)
    source = _Region()
    trk = tracker.TagTracker(TrackerConfig(tag_id=0, tag_size_mm=25.0, frames_per_observation=3), cam, source)
    region, origin = source.read_region()
    assert trk.sight(region, origin) is not None
    _compare("hardware profile, one detection (sight)", lambda: trk.sight(region, origin), args.calls)
    _compare("hardware profile, one observation of 3 frames (pom)", trk.pom, args.calls // 3, per=3)
    K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
    full = tagrender.render(0, 0.03, K, tagrender.rotation(0.05, -0.03, 0.2), np.array([0.01, 0.0, 0.3]),
                            cam.width, cam.height, noise_std=2.0, rng=np.random.default_rng(1))
    _compare("real camera, a 1024 x 512 frame (sight)", lambda: trk.sight(full), max(50, args.calls // 20))


if __name__ == "__main__":
    main()
