"""What keeping the AprilTag library's diagnostics off the output costs per detection.

The tracker wraps each detection in ``quiet.c_output_silenced()`` (fds 1 and 2 pointed at
scratch files, libc flushed, pointed back). Measured: the wrapper alone (nothing detected), and
``TagTracker.sight`` with and without it, interleaved in blocks, on the frames the hardware
profile's simulated camera gives the tracker (a 96 px region: the per-frame cost that matters
there) and on a full 1024 x 512 frame of the real hand's camera. Medians per call.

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


def _frames():
    rng = np.random.default_rng(0)
    cam = CameraConfig(width=1024, height=512, fx=800.0, fy=800.0, cx=512.0, cy=256.0)
    K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
    full = tagrender.render(0, 0.03, K, tagrender.rotation(0.05, -0.03, 0.2), np.array([0.01, 0.0, 0.3]),
                            cam.width, cam.height, noise_std=2.0, rng=rng)
    # the hardware profile's view: a 25 mm tag at 350 mm, fx 760, a 96 px region around it
    Kr = np.array([[760.0, 0, 48.0], [0, 760.0, 48.0], [0, 0, 1.0]])
    roi = tagrender.render(0, 0.025, Kr, tagrender.rotation(0.02, -0.01, 0.3), np.array([0.0, 0.0, 0.35]), 96, 96,
                           background=200, noise_std=3.0, blur_px=0.8, rng=rng)
    return [("hardware profile, 96 px region", roi, (464, 208)), ("real camera, 1024 x 512 frame", full, None)], cam


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args()
    wrapper = _median_us(_enter_exit, args.calls)
    print(f"the wrapper alone: {wrapper:.1f} us per call (median of {args.calls})")
    frames, cam = _frames()
    trk = tracker.TagTracker(TrackerConfig(tag_id=0, tag_size_mm=25.0, min_decision_margin=0.0), cam, None)
    real = tracker.c_output_silenced
    for name, frame, origin in frames:
        calls = args.calls if origin is not None else max(50, args.calls // 20)
        assert trk.sight(frame, origin) is not None, name
        with_q, without = [], []
        def one(frame=frame, origin=origin):
            trk.sight(frame, origin)
        for _ in range(10):  # interleaved blocks: the machine's load falls on both alike
            tracker.c_output_silenced = real
            with_q.append(_median_us(one, calls // 10))
            tracker.c_output_silenced = contextlib.nullcontext
            without.append(_median_us(one, calls // 10))
        tracker.c_output_silenced = real
        w, wo = float(np.median(with_q)), float(np.median(without))
        print(f"{name}: sight {wo:.0f} us without, {w:.0f} us with ({w - wo:+.1f} us, {100 * (w - wo) / wo:+.1f} %)")


def _enter_exit() -> None:
    with quiet.c_output_silenced():
        pass


if __name__ == "__main__":
    main()
