"""A process that held the tracker's detectors exits cleanly (code 0, nothing on stderr).

pupil-apriltags 1.0.4's ``Detector.__del__`` frees the tag family, then destroys the detector,
which reads and writes the freed family (``quick_decode_uninit``): at interpreter exit an
intermittent "corrupted size vs. prev_size" abort (134) or segfault (139). glibc's tunables make
the use-after-free show on every run: no thread cache, no fast bins, freed memory overwritten
(perturb) -- the destroy then follows a garbage pointer. Without the tracker's exit hook the
child below dies with 139 every time (benchmarks/exit_detectors.py; docs/architecture.md, "Tests").
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # subprocesses

ROOT = Path(__file__).resolve().parent.parent  # the subprocess imports this tree's selfid_cli
USE_AFTER_FREE_FATAL = "glibc.malloc.tcache_count=0:glibc.malloc.mxfast=0:glibc.malloc.perturb=165"


def _child(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, GLIBC_TUNABLES=USE_AFTER_FREE_FATAL, PYTHONFAULTHANDLER="1")
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


MAKE_TWO = """
import numpy as np
from selfid_cli.plants.hardware import tracker
from selfid_cli.plants.hardware.config import TrackerConfig
frame = np.zeros((120, 160), np.uint8)
dets = [tracker.detector(TrackerConfig(quad_decimate=q)) for q in (1.0, 2.0)]  # two settings: two detectors
for d in dets:
    d.detect(frame)
"""


def test_a_process_with_detectors_of_two_settings_exits_with_code_0():
    p = _child(MAKE_TWO + "print(len(tracker._DETECTORS), 'detectors')\n")
    assert (p.returncode, p.stdout, p.stderr) == (0, "2 detectors\n", "")


def test_the_exit_hook_makes_the_detectors_inert_and_the_tracker_refuses_to_detect():
    p = _child(MAKE_TWO + """
from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.hardware.config import CameraConfig
trk = tracker.TagTracker(TrackerConfig(), CameraConfig(width=160, height=120), None)
assert trk.sight(frame) is None  # a detection before exit
tracker._inert_at_exit()
print([d.tag_detector_ptr for d in dets])
try:
    trk.sight(frame)
except PlantFault as e:
    print(e)
""")
    assert (p.returncode, p.stderr) == (0, "")
    assert p.stdout.splitlines() == ["[None, None]", "the tag tracker is shut down: the process is exiting"]

