"""Signal storms against `selfid explore --backend hardware` on `selfid hardware emulate`.

Each trial starts an exploration on the emulated hand (configs/model_o.yaml with the emulator's
port and still frames), waits until 3 actions are in the run's log, sends a burst of 10 signals
10 ms apart, and then checks: the exit code (128 + the first signal: 130 SIGINT, 143 SIGTERM,
129 SIGHUP), no traceback, the run's log readable with its summary, and torque off on every
servo (read back from the emulated servos through the SDK once the port is free). ``--trials``
bursts of SIGINT only, then as many of SIGINT/SIGTERM/SIGHUP mixed (seeded).

    .venv/bin/python benchmarks/hw_signal_storm.py [--trials 20] [--seed 0] [--latency-timer 100]

``--latency-timer`` (ms) sizes the SDK's reply timeout as an FTDI latency timer would (the SDK's
default, 16, times out after about 34 ms: on a loaded machine the emulator, one more process,
can miss that).
"""

from __future__ import annotations

import argparse
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
IDS = (0, 1, 2, 3)
TORQUE_ENABLE = 64  # XM430 control table address


def selfid(latency_timer: int, *args: str, **kw) -> subprocess.Popen:
    code = (f"import sys, dynamixel_sdk.port_handler as ph; ph.LATENCY_TIMER = {latency_timer}; "
            "from selfid_cli.cli.main import main; main(sys.argv[1:])")
    return subprocess.Popen([sys.executable, "-c", code, *args], text=True, **kw)


def controls_logged(log: Path) -> int:
    from selfid_cli.logs.writer import read_log
    try:
        return len(read_log(log).get("control", [])) if log.exists() else 0
    except Exception:  # being written
        return 0


def torqued(port: str, latency_timer: int) -> list[int]:
    """The servos with torque on, read through the SDK (None read: counted as torqued)."""
    import dynamixel_sdk as dxl
    import dynamixel_sdk.port_handler as ph
    ph.LATENCY_TIMER = latency_timer
    p = dxl.PortHandler(port)
    if not p.openPort():
        raise RuntimeError(f"cannot open {port} after the run")
    try:
        p.setBaudRate(57600)
        pk = dxl.PacketHandler(2.0)
        on = []
        for i in IDS:
            for _ in range(3):
                value, comm, _err = pk.read1ByteTxRx(p, i, TORQUE_ENABLE)
                if comm == dxl.COMM_SUCCESS:
                    break
            if comm != dxl.COMM_SUCCESS or value:
                on.append(i)
        return on
    finally:
        p.closePort()


def trial(k: int, burst: list[int], tmp: Path, run_cfg: Path, port: str, latency_timer: int) -> dict:
    from selfid_cli.logs.writer import read_log
    session = tmp / f"s{k:03d}"
    proc = selfid(latency_timer, "explore", "--session", str(session), "--initial", "200", "--config",
                  str(run_cfg), "-q", stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    log = session / "runs" / "001-explore.mcap"
    t0 = time.monotonic()
    while proc.poll() is None and controls_logged(log) < 3:
        if time.monotonic() - t0 > 120:
            proc.kill()
            raise RuntimeError("no 3 actions within 120 s")
        time.sleep(0.05)
    if proc.poll() is not None:
        out, err = proc.communicate()
        raise RuntimeError(f"the run ended before the burst (exit {proc.returncode}): {err.strip()[-400:]}")
    for sig in burst:
        proc.send_signal(sig)
        time.sleep(0.01)
    out, err = proc.communicate(timeout=120)
    try:
        summary = read_log(log)["summary"][0]["status"]
    except Exception as exc:
        summary = f"unreadable ({type(exc).__name__})"
    on = torqued(port, latency_timer)
    return {"first": signal.Signals(burst[0]).name, "expected": 128 + burst[0], "code": proc.returncode,
            "traceback": "Traceback" in err, "summary": summary, "torqued": on}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20, help="trials of each kind (SIGINT only, mixed)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--latency-timer", type=int, default=100)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    kinds = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
    bursts = [("SIGINT x10", [signal.SIGINT] * 10) for _ in range(args.trials)]
    bursts += [("mixed", [rng.choice(kinds) for _ in range(10)]) for _ in range(args.trials)]
    with tempfile.TemporaryDirectory(prefix="selfid-storm-") as d:
        tmp = Path(d)
        emu = selfid(args.latency_timer, "hardware", "emulate", "--ids", ",".join(map(str, IDS)), "--frames-dir",
                     str(tmp / "frames"), "--frame-count", "30", stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        assert emu.stdout is not None
        port = emu.stdout.readline().strip()
        try:
            hw = (ROOT / "configs" / "model_o.yaml").read_text()
            hw = hw.replace("port: /dev/ttyUSB0", f"port: {port}").replace('source: "0"', f"source: {tmp / 'frames'}")
            (tmp / "hw.yaml").write_text(hw)
            run_cfg = tmp / "run.yaml"
            run_cfg.write_text(f"backend: hardware\nhardware: {tmp / 'hw.yaml'}\n")
            print(f"emulator on {port}; {len(bursts)} trials, 10 signals 10 ms apart each")
            rows = []
            for k, (kind, burst) in enumerate(bursts):
                r = trial(k, burst, tmp, run_cfg, port, args.latency_timer)
                r["kind"] = kind
                rows.append(r)
                ok = r["code"] == r["expected"] and not r["torqued"] and not r["traceback"] and r["summary"] == "interrupted"
                print(f"{k + 1:3d} {kind:10s} first {r['first']:7s} exit {r['code']} (want {r['expected']}) "
                      f"torque on {r['torqued'] or 'none'} log {r['summary']}{'' if ok else '  <-- FAIL'}", flush=True)
        finally:
            emu.send_signal(signal.SIGINT)
            emu.wait(timeout=30)
    for kind in ("SIGINT x10", "mixed"):
        rs = [r for r in rows if r["kind"] == kind]
        codes: dict[int, int] = {}
        for r in rs:
            codes[r["code"]] = codes.get(r["code"], 0) + 1
        print(f"{kind}: {len(rs)} trials; torque off on every servo in {sum(not r['torqued'] for r in rs)}, "
              f"servos left torqued {sum(len(r['torqued']) for r in rs)}; exit code as the first signal in "
              f"{sum(r['code'] == r['expected'] for r in rs)} (codes {dict(sorted(codes.items()))}); "
              f"log finished in {sum(r['summary'] == 'interrupted' for r in rs)}; tracebacks {sum(r['traceback'] for r in rs)}")


if __name__ == "__main__":
    main()
