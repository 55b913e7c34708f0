"""The AprilTag C library's own output stays off the command's stdout and stderr (issue 12, item 5).

libapriltag (pupil-apriltags 1.0.4) writes diagnostics from C straight to the process's file
descriptors: "Error, more than one new minima found." (its pose solver, fd 2, for an ambiguous
pose), "WARNING: maximum iters (...)" (its SVD, printf: libc's buffered stdout, fd 1). The tracker
silences them around each detection at the fd level, and forwards whatever else reached the
descriptors meanwhile (another thread's output).
"""

import subprocess
import sys
from pathlib import Path

import numpy as np

from selfid_cli.plants.hardware import tagrender
from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig
from selfid_cli.plants.hardware.tracker import TagTracker, detector

ROOT = Path(__file__).resolve().parent.parent  # the subprocess imports this tree's selfid_cli
CAM = CameraConfig(width=640, height=480, fx=600.0, fy=600.0, cx=320.0, cy=240.0)
K = np.array([[CAM.fx, 0, CAM.cx], [0, CAM.fy, CAM.cy], [0, 0, 1.0]])


def _ambiguous_frame():
    """A 20 mm tag at 0.31 m, tilted 14 degrees, blurred, no noise: one of the frames a search over
    random poses found for which the library's pose solver prints its "more than one new minima"."""
    R = tagrender.rotation(-0.23952689874723088, 0.06894529073711275, 2.9640840995091358)
    t = np.array([0.042992222138254904, 0.013777234356156479, 0.3082927547160962])
    return tagrender.render(0, 0.02, K, R, t, CAM.width, CAM.height, blur_px=2.0)


def test_the_librarys_more_than_one_new_minima_line_does_not_reach_the_output(capfd):
    frame = _ambiguous_frame()
    cfg = TrackerConfig(tag_id=0, tag_size_mm=20.0)
    capfd.readouterr()
    detector(cfg).detect(frame, estimate_tag_pose=True, camera_params=(600.0, 600.0, 320.5, 240.5), tag_size=0.02)
    out, err = capfd.readouterr()
    assert "more than one new minima" in out + err, "the frame no longer makes the library print: find another"
    s = TagTracker(cfg, CAM, None).sight(frame)
    out, err = capfd.readouterr()
    assert s is not None  # the detection itself is kept: only the library's line goes
    assert "minima" not in out + err, (out, err)


# a tracker whose detector's C code prints, as libapriltag's does, from two threads at once while
# a third prints from Python: run as its own process, so that its stdout and stderr are real pipes
CHATTY = r"""
import ctypes, os, sys, threading
import numpy as np
from selfid_cli.plants.hardware import tracker
from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig

libc = ctypes.CDLL(None)
inside = threading.Barrier(3, timeout=60)   # both detections and the talker are inside
talked = threading.Barrier(3, timeout=60)   # the talker has printed

class Chatty:
    def detect(self, img, **kw):
        # printf: into libc's stdout buffer (a pipe: fully buffered), written out only when flushed
        libc.printf(b"WARNING: maximum iters (maximum = 1000, matrix 9 x 9, max=0.000001000000000)\n")
        libc.write(2, b"Error, more than one new minima found.\n", 39)
        inside.wait()
        talked.wait()
        return []

tracker._create = lambda cfg: Chatty()  # no real detector: several crash at exit (NOTES.md)
cam = CameraConfig(width=64, height=48)
trackers = [tracker.TagTracker(TrackerConfig(quad_decimate=q), cam, None) for q in (2.0, 3.0)]  # two detectors
for t in trackers:
    t.detector = Chatty()
print("python: before", end="\n", flush=False)  # still in Python's buffer when detection starts

def talker():
    inside.wait()
    print("python: from another thread", flush=True)
    sys.stderr.write("python: stderr from another thread\n")
    sys.stderr.flush()
    talked.wait()

threads = [threading.Thread(target=t.sight, args=(np.zeros((48, 64), np.uint8),)) for t in trackers]
threads.append(threading.Thread(target=talker))
for th in threads:
    th.start()
for th in threads:
    th.join()
print("python: after", flush=True)
sys.stderr.write("python: stderr after\n")
libc.printf(b"C: after\n")
libc.fflush(None)
"""


def test_c_output_is_silenced_and_python_output_kept_with_threads():
    proc = subprocess.run([sys.executable, "-c", CHATTY], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    out, err = proc.stdout.splitlines(), proc.stderr.splitlines()
    assert "WARNING: maximum iters" not in proc.stdout and "minima" not in proc.stderr, (proc.stdout, proc.stderr)
    assert out[0] == "python: before" and out[-2:] == ["python: after", "C: after"], out
    assert sorted(out) == sorted(["python: before", "python: from another thread", "python: after", "C: after"]), out
    assert err == ["python: stderr from another thread", "python: stderr after"], err
