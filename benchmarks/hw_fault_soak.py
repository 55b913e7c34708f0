"""A fault-injection soak of the hardware backend: exploration steps through dynamixel-sdk's port
against the project's Protocol 2.0 emulator, with status packets dropped, CRC-corrupted,
truncated and sent late past all the tries of a read.

``--steps`` exploration steps (random actions in [-l, l]^2, as `explore` makes, through
``HardwarePlant.execute``: sync write of the goals, state reads until the motion settles, the
hardware-error reads) on the four emulated servos of the Model O. Each status packet is faulted
with probability ``--drop``, ``--corrupt``, ``--truncate``, ``--late`` (seeded). The emulator
logs every status packet it meant to send (request index, servo, parameters, fault); the bus logs
every reply it took as an answer (request index, servo, parameters): each taken value is
checked against the one the emulator sent for that very request, from its registers, and must
not be one that was faulted (a late reply is whole, only late: it may be taken). A step whose
transactions fail (no valid reply within the tries or the step's retry budget) is counted as
lost and the soak goes on; a step stopped for any other reason is counted apart (it should not
happen: the bus is on trial, and the camera is one still frame, so the tag-motion checks are off).
A late reply is ``--late-s`` late (0.3 s: past the four tries of any read at LATENCY_TIMER 16,
about 170 ms, and inside the next read's), so the whole bus waits and the next transactions'
replies come late too.

    .venv/bin/python benchmarks/hw_fault_soak.py [--steps 10000] [--seed 0] [--latency-timer 16]
        [--drop 0.0067 --corrupt 0.0067 --truncate 0 --late 0.0067 --late-s 0.3]

Prints retries, stale and garbled packets discarded, steps lost (and why), misread values.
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
          motion_check_units: 0, motion_check_actions: 0}}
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
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=0)
    for name, share in (("drop", 0.02 / 3), ("corrupt", 0.02 / 3), ("truncate", 0.0), ("late", 0.02 / 3)):
        ap.add_argument(f"--{name}", type=float, default=share, help=f"share of status packets {name}")
    ap.add_argument("--latency-timer", type=int, default=16, help="ms, the SDK's reply timeout is 2x this + 2 ms")
    ap.add_argument("--late-s", type=float, default=0.3, help="how late, s (default 0.3: past all four tries)")
    args = ap.parse_args()

    import dynamixel_sdk.port_handler as ph
    ph.LATENCY_TIMER = args.latency_timer
    from selfid_cli.core.plant import PlantFault
    from selfid_cli.plants.hardware.config import load_hardware_config
    from selfid_cli.plants.hardware.emulator import EmulatedServo, Protocol2Emulator
    from selfid_cli.plants.hardware.emulator.faults import FaultPlan
    from selfid_cli.plants.hardware.plant import HardwarePlant

    late_s = args.late_s
    from selfid_cli.plants.hardware.transport import TransactionFailed
    plan = FaultPlan(drop=args.drop, corrupt=args.corrupt, truncate=args.truncate, late=args.late,
                     late_s=late_s, seed=args.seed)
    servos = [EmulatedServo(i, position=float(900 + 300 * k), contact_at=float(1700 + 300 * k))
              for k, i in enumerate((0, 1, 2, 3))]
    rng = np.random.default_rng(args.seed)
    sent: dict[tuple[int, int], tuple[bytes, str | None]] = {}
    faults: dict[str, int] = {}
    taken_checked = taken_late = misread = 0
    lost: list[str] = []   # steps whose transactions failed
    other: list[str] = []  # steps stopped for anything else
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
                except TransactionFailed as exc:
                    lost.append(str(exc))
                except PlantFault as exc:
                    other.append(str(exc))
                if step % 100 == 99:
                    check()
                    tx = plant.bus.tx
                    print(f"step {step + 1}: {time.monotonic() - t0:.0f} s, retries {tx.stats['retries']}, "
                          f"lost {len(lost)}, other {len(other)}, misread {misread}", flush=True)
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
    print(f"steps lost to a failed read or write: {len(lost)}" + (f" (first: {lost[0]})" if lost else ""))
    print(f"steps stopped for another reason: {len(other)}" + (f" (first: {other[0]})" if other else ""))
    print(f"torque on after close: {torqued or 'none'}")


if __name__ == "__main__":
    main()
