"""How soon does a run stop once its tag freezes (comes loose, the object pinned)? Closed loop on
the byte-level servo emulator with the tests' synthetic camera (tests/hwfakes.py: real tag36h11
frames whose tag follows the emulated servos, with sensor noise), through `selfid explore` and
`selfid trace` on the hardware backend.

``--runs`` explore runs (``--initial 40``) whose tag freezes after a random action (8-24), and
as many traces (square) on a session explored once beforehand, whose tag freezes after a random
action of the trace (3-12): for each, the actions executed after the freeze until the run
stopped (the camera counts the observations: the start's, then one per action), and the stop's
reason.

    .venv/bin/python benchmarks/frozen_tag.py [--runs 20] [--seed 0]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))


def selfid(*args) -> tuple[int, str]:
    from selfid_cli.cli.main import main
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, out.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    import dynamixel_sdk.port_handler as ph
    import hwfakes

    import selfid_cli.plants.hardware.plant as plant
    ph.LATENCY_TIMER = hwfakes.LATENCY_TIMER  # as the tests: a loaded machine's slack
    rng = np.random.default_rng(args.seed)

    class FreezingCamera(hwfakes.SyntheticCamera):
        """The synthetic camera, the tag frozen after action ``after``: held where that action
        left it (the frames as noisy), from the observation after it on (the start's is the 1st)."""

        def __init__(self, emu, after: int | None):
            super().__init__(emu)
            self.observations, self.after = 0, after

        def fresh(self) -> None:
            self.observations += 1
            if self.after is not None and self.observations > self.after and self._first_pose is None:
                self._first_pose = self.pose()
                self.stuck = True

    results: dict[str, list[tuple[int | None, str]]] = {"explore": [], "trace": []}
    with tempfile.TemporaryDirectory() as d, hwfakes.Protocol2Emulator(hwfakes.hand_servos()) as emu:
        hw = Path(d) / "hw.yaml"
        hw.write_text(hwfakes.hw_yaml(emu.port))
        run = Path(d) / "run.yaml"
        run.write_text(f"backend: hardware\nhardware: {hw}\n")
        cam: FreezingCamera | None = None
        plant.open_source = lambda cfg: cam  # type: ignore[assignment,return-value]
        cam = FreezingCamera(emu, None)
        code, out = selfid("explore", "--session", Path(d) / "base", "--initial", 30, "--config", run, "-q")
        if code:
            raise SystemExit(f"the base session's exploration failed: {out}")
        for k in range(args.runs):
            for kind in ("explore", "trace"):
                after = int(rng.integers(8, 25) if kind == "explore" else rng.integers(3, 13))
                cam = FreezingCamera(emu, after)
                if kind == "explore":
                    code, out = selfid("explore", "--session", Path(d) / f"e{k}", "--initial", 40, "--config", run, "-q")
                else:
                    code, out = selfid("trace", "square", "--session", Path(d) / "base", "-q")
                why = next((x for x in out.splitlines() if x.startswith("status")), out.strip()[-200:])
                stopped = "does not move with the servos" in why
                results[kind].append(((cam.observations - 1 - after) if stopped else None, why))
                print(f"{kind} {k}: frozen after action {after}: " + (f"stopped {results[kind][-1][0]} actions later"
                      if stopped else f"not stopped: {why}"), flush=True)
    for kind, rows in results.items():
        after = [a for a, _ in rows if a is not None]
        print(f"{kind}: {len(after)} of {len(rows)} stopped by the motion check; actions after the freeze: "
              + (f"median {np.median(after):.1f}, min {min(after)}, max {max(after)}" if after else "-"))


if __name__ == "__main__":
    main()
