"""Does a process that holds pupil-apriltags detectors exit cleanly?

Runs N child processes; each makes the tracker's detectors for K settings (tracker.detector(),
as the hardware backend and the simulated camera do), runs a detection on each, and exits.
Counts the children's exit codes (0: clean; 134: SIGABRT, glibc's heap checks; 139: SIGSEGV).

  .venv/bin/python benchmarks/exit_detectors.py --runs 50 --settings 2
  MALLOC_PERTURB_=165 .venv/bin/python benchmarks/exit_detectors.py --runs 50 --settings 1

MALLOC_PERTURB_ makes glibc fill freed memory with a byte: a read of freed memory then sees
that byte instead of whatever was left there, so a use-after-free shows on every run.
"""

from __future__ import annotations

import argparse
import collections
import subprocess
import sys

CHILD = """
import numpy as np
from selfid_cli.plants.hardware import tracker
from selfid_cli.plants.hardware.config import TrackerConfig
frame = np.zeros((120, 160), np.uint8)
for q in [1.0, 2.0, 3.0, 4.0][:{k}]:
    tracker.detector(TrackerConfig(quad_decimate=q)).detect(frame)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--settings", type=int, default=2, choices=(1, 2, 3, 4), help="detectors per process")
    args = ap.parse_args()
    codes: collections.Counter = collections.Counter()
    tails: dict[int, str] = {}
    for _ in range(args.runs):
        p = subprocess.run([sys.executable, "-c", CHILD.format(k=args.settings)], capture_output=True, text=True)
        code = p.returncode if p.returncode >= 0 else 128 - p.returncode
        codes[code] += 1
        if code and p.stderr.strip():
            tails.setdefault(code, p.stderr.strip().splitlines()[-1])
    print(f"{args.runs} runs, {args.settings} detector(s) each: "
          + ", ".join(f"exit {c}: {n}" for c, n in sorted(codes.items())))
    for c, line in sorted(tails.items()):
        print(f"  exit {c}: {line}")


if __name__ == "__main__":
    main()
