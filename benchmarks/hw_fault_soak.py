"""A fault-injection soak of the hardware backend: exploration steps through dynamixel-sdk's port
against the project's Protocol 2.0 emulator, with status packets dropped, CRC-corrupted,
truncated and sent late past the reply timeout.

``--steps`` exploration steps (random actions in [-l, l]^2, as `explore` makes, through
``HardwarePlant.execute``: sync write of the goals, state reads until the motion settles, the
hardware-error reads) on the four emulated servos of the Model O. Each status packet is faulted
with probability ``--drop``, ``--corrupt``, ``--truncate``, ``--late`` (seeded). The emulator
logs every status packet it meant to send (request index, servo, parameters, fault); the bus logs
every reply it took as an answer (request index, servo, parameters): each taken value is
checked against the one the emulator sent for that very request, from its registers, and must
not be one that was faulted (a late reply is whole, only late: it may be taken). A step whose
transactions fail within the step's retry budget is counted as lost and the soak goes on.

    .venv/bin/python benchmarks/hw_fault_soak.py [--steps 2000] [--seed 0] [--latency-timer 16]

The camera is one still frame (the bus is what is soaked here). Prints retries, stale and
garbled packets discarded, steps lost, misread values.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

HW_YAML = """servos:
  port: {port}
  motors:
    - {{id: 0, role: abduction, control: null, min: 0.0, max: 0.7, hold: 0.0}}
    - {{id: 1, role: finger_right, control: 0, min: 0.22, max: 0.92}}
    - {{id: 2, role: finger_left, control: 0, min: 0.13, max: 0.83}}
    - {{id: 3, role: thumb, control: 1, min: 0.27, max: 0.97}}
  max_step_units: 6.0
  start: close
  start_units: [40.0, 40.0]
  close_time_s: 0.3
  settle_timeout_s: 0.5
  poll_interval_s: 0.005
camera: {{source: unused, width: 640, height: 480, fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0,
          warmup_frames: 0, flush_frames: 0}}
# one still frame (the bus is on trial, not the camera): no frozen-feed or tag-motion checks
tracker: {{tag_id: 0, tag_size_mm: 30.0, frames_per_observation: 1, max_retry_frames: 5, frozen_frames: 0,
          motion_check_units: 0}}
"""


class StillCamera:
    description = "one still frame"

    def __init__(self) -> None:
        from selfid_cli.plants.hardware import tagrender
        K = np.array([[600.0, 0, 320.0], [0, 600.0, 240.0], [0, 0, 1.0]])
        self.frame = tagrender.render(0, 0.03, K, tagrender.rotation(), np.array([0.0, 0.0, 0.3]), 640, 480,
                                      supersample=1)

    def read(self) -> np.ndarray:
        return self.frame

    def fresh(self) -> None:
        pass

    def close(self) -> None:
        pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    for name in ("drop", "corrupt", "truncate", "late"):
        ap.add_argument(f"--{name}", type=float, default=0.01, help=f"share of status packets {name}")
    ap.add_argument("--latency-timer", type=int, default=16, help="ms, the SDK's reply timeout is 2x this + 2 ms")
    ap.add_argument("--late-s", type=float, default=None, help="how late (default: 1.5x the short reply timeout)")
    args = ap.parse_args()

    import dynamixel_sdk.port_handler as ph
    ph.LATENCY_TIMER = args.latency_timer
    from selfid_cli.core.plant import PlantFault
    from selfid_cli.plants.hardware.config import load_hardware_config
    from selfid_cli.plants.hardware.emulator import EmulatedServo, Protocol2Emulator
    from selfid_cli.plants.hardware.emulator.faults import FaultPlan
    from selfid_cli.plants.hardware.plant import HardwarePlant

    late_s = args.late_s if args.late_s is not None else 1.5 * (2 * args.latency_timer + 2) / 1000
    plan = FaultPlan(drop=args.drop, corrupt=args.corrupt, truncate=args.truncate, late=args.late,
                     late_s=late_s, seed=args.seed)
    servos = [EmulatedServo(i, position=float(900 + 300 * k), contact_at=float(1700 + 300 * k))
              for k, i in enumerate((0, 1, 2, 3))]
    rng = np.random.default_rng(args.seed)
    sent: dict[tuple[int, int], tuple[bytes, str | None]] = {}
    faults: dict[str, int] = {}
    taken_checked = taken_late = misread = 0
    lost: list[str] = []
    with tempfile.TemporaryDirectory() as d, Protocol2Emulator(servos, audit=True, log_packets=False) as emu:
        hw = Path(d) / "hw.yaml"
        hw.write_text(HW_YAML.format(port=emu.port))
        cfg = load_hardware_config(str(hw))
        plant = HardwarePlant(cfg, source=StillCamera())  # set up on a clean line
        assert plant.bus.tx is not None
        plant.bus.tx.audit = []
        emu.set_faults(plan)
        t0 = time.monotonic()

        def check() -> None:
            nonlocal taken_checked, taken_late, misread
            for kind, entry in emu.take_log():
                if kind == "reply":
                    sent[(entry[0], entry[1])] = (entry[3], entry[4])
                elif kind == "fault":
                    faults[entry[2]] = faults.get(entry[2], 0) + 1
            assert plant.bus.tx is not None and plant.bus.tx.audit is not None
            pending = []
            for req, sid, params in plant.bus.tx.audit:
                if (req, sid) not in sent:
                    pending.append((req, sid, params))  # the emulator's log is a little behind
                    continue
                values, fault = sent.pop((req, sid))
                taken_checked += 1
                taken_late += fault == "late"
                if params != values[:len(params)] or fault not in (None, "late"):
                    misread += 1
                    print(f"MISREAD request {req} servo {sid}: took {params.hex()}, sent {values.hex()} ({fault})")
            plant.bus.tx.audit[:] = pending

        try:
            for step in range(args.steps):
                lo, hi = plant.headroom()
                u = rng.uniform(np.maximum(lo, -2.0), np.minimum(hi, 2.0))
                try:
                    plant.execute(u)
                except PlantFault as exc:
                    lost.append(str(exc))
                if step % 100 == 99:
                    check()
                    tx = plant.bus.tx
                    print(f"step {step + 1}: {time.monotonic() - t0:.0f} s, retries {tx.stats['retries']}, "
                          f"lost {len(lost)}, misread {misread}", flush=True)
            emu.set_faults(FaultPlan())
            emu.wait_until(lambda: False if plant.bus.tx is None else all(
                (r, i) in sent or any(k == "reply" and (e[0], e[1]) == (r, i) for k, e in emu.log)
                for r, i, _ in plant.bus.tx.audit), timeout=10, what="the emulator's log")
            for kind, entry in emu.log:  # what take_log left behind
                if kind == "reply":
                    sent[(entry[0], entry[1])] = (entry[3], entry[4])
            check()
            stats = dict(plant.bus.tx.stats)
        finally:
            plant.close()
        torqued = [i for i, v in emu.servos.items() if v.torque]
    wall = time.monotonic() - t0
    print(f"\n{args.steps} steps in {wall:.0f} s; faults injected: {dict(sorted(faults.items()))} "
          f"(drop/corrupt/truncate/late {args.drop:g}/{args.corrupt:g}/{args.truncate:g}/{args.late:g} of "
          f"status packets, late by {late_s * 1000:.0f} ms, LATENCY_TIMER {args.latency_timer} ms)")
    print(f"replies taken and checked against the emulator's registers: {taken_checked} "
          f"({taken_late} of them late but whole); misread: {misread}")
    print(f"retries {stats['retries']}, timeouts {stats['timeouts']}, stale packets discarded {stats['stale']}, "
          f"garbled (bad CRC) {stats['bad_crc']}, bytes drained before sending {stats['drained_bytes']}")
    print(f"steps lost: {len(lost)}" + (f" (first: {lost[0]})" if lost else ""))
    print(f"torque on after close: {torqued or 'none'}")


if __name__ == "__main__":
    main()
