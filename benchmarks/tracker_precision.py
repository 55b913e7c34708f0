"""How precise are the tag tracker's detector settings? The AprilRobotics reference images
(the apriltag repository's test/data: photographs of tag36h11 tags, each with a file of the
reference detector's corners, 47 tags in 3 images) detected with pupil-apriltags under each
setting; a tag counts as found when a detection of its id has its centre within 3 px of the
reference's, and as precise when every one of its 4 corners is within 0.5 px of the reference's
(the reference's own test allows 0.1 px, with its settings: quad_decimate 1, refine_edges off).

    git -C <apriltag clone> archive HEAD test/data | tar -x -C /tmp   # (or copy the folder)
    .venv/bin/python benchmarks/tracker_precision.py --images /tmp/test/data [--repeat 5]

Prints, per setting (quad_decimate, refine_edges; decode_sharpening 0.25 and quad_sigma 0 as
the tracker uses): tags found, tags precise, the largest corner error, and the time of one
detection of the three images (median of --repeat, this machine; same-run ratios only).

Then the same settings through the project's own ``TagTracker`` on synthetic frames
(tagrender, known poses): ``hand``, the real hand's camera as configs/model_o.yaml has it
(1024 x 512, fx 800, a 30 mm tag at 0.3 m, 12 random poses, noise 1.5, blur 0.5 px: the
tracker test's frames): the largest centre error (px) and POM error (mm), and the time of a
full-frame detection; ``sim``, frames like the simulated hardware profile's camera (fx 760, a
25 mm tag at 0.35 m, noise 3, blur 0.8 px, the tracker's 96 px region): the tracker's noise, one
frame's POM standard deviation in the image plane (mm), over 40 frames of each of 6 poses.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

import numpy as np

_LINE = re.compile(r"(\d+),\s*\(([-\d.]+) ([-\d.]+)\),\s*\(([-\d.]+) ([-\d.]+)\),\s*\(([-\d.]+) ([-\d.]+)\),"
                   r"\s*\(([-\d.]+) ([-\d.]+)\)")


def references(folder: Path) -> list[tuple[np.ndarray, list[tuple[int, np.ndarray]]]]:
    """[(grayscale image, [(tag id, corners (4, 2))])] for every image with a corner file."""
    import cv2
    out = []
    for txt in sorted(folder.glob("*.txt")):
        img = next((txt.with_suffix(s) for s in (".jpg", ".png", ".pgm") if txt.with_suffix(s).exists()), None)
        if img is None:
            continue
        tags = []
        for line in txt.read_text().splitlines():
            m = _LINE.match(line.strip())
            if m:
                v = [float(x) for x in m.groups()]
                tags.append((int(v[0]), np.array(v[1:]).reshape(4, 2)))
        gray = cv2.imread(str(img), cv2.IMREAD_GRAYSCALE)
        if gray is not None and tags:
            out.append((gray, tags))
    return out


def score(dets, tags) -> tuple[int, int, float]:
    """(tags found, tags with every corner within 0.5 px, largest corner error of those found)."""
    found = precise = 0
    worst = 0.0
    for tid, ref in tags:
        mine = [d for d in dets if d.tag_id == tid and np.linalg.norm(np.asarray(d.center) - ref.mean(axis=0)) < 3.0]
        if not mine:
            continue
        err = min(float(np.linalg.norm(np.asarray(d.corners) - ref, axis=1).max()) for d in mine)
        found += 1
        precise += err <= 0.5
        worst = max(worst, err)
    return found, precise, worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=Path, required=True, help="the apriltag repository's test/data folder")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    from pupil_apriltags import Detector
    refs = references(args.images)
    if not refs:
        raise SystemExit(f"{args.images}: no image with a corner file (.txt) found")
    total = sum(len(t) for _, t in refs)
    print(f"{len(refs)} images, {total} reference tags")
    print(f"{'quad_decimate':>13s} {'refine_edges':>12s} {'found':>7s} {'precise':>8s} {'worst px':>9s} {'ms':>7s}")
    for decimate in (1.0, 1.5, 2.0, 3.0, 4.0):
        for refine in (0, 1):
            det = Detector(families="tag36h11", nthreads=1, quad_decimate=decimate, refine_edges=refine)
            found = precise = 0
            worst = 0.0
            for gray, tags in refs:
                f, p, w = score(det.detect(gray), tags)
                found, precise, worst = found + f, precise + p, max(worst, w)
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                for gray, _ in refs:
                    det.detect(gray)
                times.append(time.perf_counter() - t0)
            print(f"{decimate:13g} {refine:12d} {found:4d}/{total} {precise:5d}/{total} {worst:9.2f} "
                  f"{1000 * float(np.median(times)):7.1f}")
    synthetic([(1.0, 0), (1.0, 1), (2.0, 0), (2.0, 1)], args.repeat)


def synthetic(settings, repeat: int) -> None:
    from selfid_cli.plants.hardware import tagrender
    from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig
    from selfid_cli.plants.hardware.tracker import TagTracker
    hand = CameraConfig(width=1024, height=512, fx=800.0, fy=800.0, cx=512.0, cy=256.0)
    sim = CameraConfig(width=1024, height=512, fx=760.0, fy=760.0, cx=512.0, cy=256.0)
    print(f"\n{'quad_decimate':>13s} {'refine_edges':>12s} {'hand: centre px':>15s} {'POM mm':>7s} {'ms/frame':>9s} "
          f"{'sim: noise mm':>13s} {'floor mm':>9s}")
    for decimate, refine in settings:
        rng = np.random.default_rng(0)
        cfg = TrackerConfig(tag_id=5, tag_size_mm=30.0, quad_decimate=decimate, refine_edges=bool(refine))
        trk = TagTracker(cfg, hand, None)
        K = np.array([[hand.fx, 0, hand.cx], [0, hand.fy, hand.cy], [0, 0, 1.0]])
        px = mm = 0.0
        times = []
        for _ in range(12):
            R = tagrender.rotation(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-np.pi, np.pi))
            t = np.r_[rng.uniform(-0.06, 0.06, 2), 0.3]
            frame = tagrender.render(5, 0.03, K, R, t, hand.width, hand.height, noise_std=1.5, blur_px=0.5, rng=rng)
            for _ in range(repeat):
                t0 = time.perf_counter()
                s = trk.sight(frame)
                times.append(time.perf_counter() - t0)
            if s is None:
                px = mm = float("inf")
                continue
            px = max(px, float(np.linalg.norm(s.center_px - tagrender.project(K, R, t, np.zeros((1, 3)))[0])))
            mm = max(mm, float(np.linalg.norm(s.position_mm - t * 1000)))
        scfg = TrackerConfig(tag_id=5, tag_size_mm=25.0, quad_decimate=decimate, refine_edges=bool(refine))
        strk = TagTracker(scfg, sim, None)
        Ks = np.array([[sim.fx, 0, sim.cx], [0, sim.fy, sim.cy], [0, 0, 1.0]])
        sds = []
        for _ in range(6):
            R = tagrender.rotation(*rng.uniform(-0.1, 0.1, 2), rng.uniform(-np.pi, np.pi))
            t = np.r_[rng.uniform(-0.02, 0.02, 2), 0.35]
            c = tagrender.project(Ks, R, t, np.zeros((1, 3)))[0].round().astype(int)
            x0, y0 = int(c[0]) - 48, int(c[1]) - 48
            pos = []
            for _ in range(40):
                frame = tagrender.render(5, 0.025, Ks, R, t, sim.width, sim.height, noise_std=3.0, blur_px=0.8,
                                         rng=rng, supersample=2)
                s = strk.sight(frame[y0:y0 + 96, x0:x0 + 96], (x0, y0))
                if s is not None:
                    pos.append(s.position_mm[:2])
            if len(pos) > 2:
                sds.append(float(np.asarray(pos).std(axis=0, ddof=1).mean()))
        noise = float(np.median(sds)) if sds else float("nan")
        floor = max(0.05, 4 * noise * np.sqrt(2 / 3))
        print(f"{decimate:13g} {refine:12d} {px:15.3f} {mm:7.3f} {1000 * float(np.median(times)):9.1f} "
              f"{noise:13.4f} {floor:9.3f}")


if __name__ == "__main__":
    main()
