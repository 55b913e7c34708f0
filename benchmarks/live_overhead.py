"""What --live costs when no client is connected, measured against a baseline in the same run.

Whole simulated traces (the README's: the square on the orange cube, from a session explored
with 20 actions), each from a fresh copy of the same explored session, alternately without
and with the live stream (ABBA order, so drift on a loaded machine falls on both arms); the
live runs include starting and stopping the server, as a command does. Prints, for each arm,
the median wall time and the median CPU time of the process (all its threads: the server's
too), and the ratios live / baseline (the bound: under 1.05); checks that both arms executed
the same controls. Then the direct cost: the time the run's thread spends handing messages to
the stream during a live trace, and one message's cost with no client.

Wall time is what the bound is about, but on a loaded machine it varies by tens of percent
between identical runs; CPU time and the direct cost are the steadier figures there.

    .venv/bin/python benchmarks/live_overhead.py [--repeats 12] [--trajectory square] [--object orange_cube]

Needs the extra 'live' (foxglove-sdk).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from selfid_cli.logs.live import LiveStream
from selfid_cli.logs.writer import read_log
from selfid_cli.runs import plan as app


class Timed:
    """The stream, with the time spent in its publish summed (the run's thread's whole cost)."""

    def __init__(self, stream: LiveStream):
        self.stream, self.spent, self.count = stream, 0.0, 0

    def publish(self, topic: str, log_time_ns: int, data: bytes) -> None:
        t0 = time.perf_counter()
        self.stream.publish(topic, log_time_ns, data)
        self.spent += time.perf_counter() - t0
        self.count += 1


def one_trace(template: Path, where: Path, trajectory: str, live: bool) -> dict:
    shutil.copytree(template, where)
    t0, c0 = time.perf_counter(), time.process_time()
    timed = None
    if live:
        with LiveStream(0) as stream:
            timed = Timed(stream)
            out = app.trace(trajectory, str(where), live=timed)
    else:
        out = app.trace(trajectory, str(where))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    log = read_log(out.log)
    return {"wall": wall, "cpu": cpu, "controls": log["control"], "messages": sum(len(v) for v in log.values()),
            "publish": timed.spent if timed else 0.0, "published": timed.count if timed else 0}


def per_message(n: int) -> tuple[float, float]:
    """Seconds to publish one /pom message with no client (best of 3), and to start and stop a server."""
    data = b'{"timestamp": {"sec": 1, "nsec": 2}, "frame_id": "camera", "pose": {"position": {"x": 0.001, ' \
           b'"y": 0.075, "z": 0.02}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}'
    t0 = time.perf_counter()
    with LiveStream(0) as stream:
        start_stop = time.perf_counter() - t0
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            for i in range(n):
                stream.publish("/pom", i, data)
            best = min(best, (time.perf_counter() - t0) / n)
    return best, start_stop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=12, help="traces of each arm")
    ap.add_argument("--trajectory", default="square")
    ap.add_argument("--object", default="orange_cube")
    ap.add_argument("--messages", type=int, default=20000, help="messages of the per-message timing")
    args = ap.parse_args()
    with threadpool_limits(limits=1), tempfile.TemporaryDirectory() as tmp:  # as the CLI runs
        d = Path(tmp)
        template = d / "explored"
        app.explore(str(template), object=args.object, initial=20)
        runs: dict[bool, list[dict]] = {False: [], True: []}
        for i in range(args.repeats):
            for live in ((False, True) if i % 2 == 0 else (True, False)):
                runs[live].append(one_trace(template, d / f"r{i}-{int(live)}", args.trajectory, live))
        controls = {r_["controls"] == runs[False][0]["controls"] for arm in runs.values() for r_ in arm}
        med = {(live, k): statistics.median(r_[k] for r_ in runs[live]) for live in runs for k in ("wall", "cpu")}
        first = runs[True][0]
        print(f"trace {args.trajectory} on {args.object} (sim), {args.repeats} traces each, alternated; "
              f"{len(first['controls'])} actions, {first['messages']} log messages per trace")
        for k, name in (("wall", "wall time"), ("cpu", "CPU time (process)")):
            b, lv = med[(False, k)], med[(True, k)]
            paired = statistics.median(y[k] / x[k] for x, y in zip(runs[False], runs[True]))
            print(f"  {name:19s} without --live {b:6.3f} s   with --live, no client {lv:6.3f} s   "
                  f"ratio {lv / b:.4f}  (paired: median {paired:.4f})   bound < 1.05")
        print(f"  spread of wall time, without: {min(r_['wall'] for r_ in runs[False]):.3f} .. "
              f"{max(r_['wall'] for r_ in runs[False]):.3f} s; with: {min(r_['wall'] for r_ in runs[True]):.3f} .. "
              f"{max(r_['wall'] for r_ in runs[True]):.3f} s")
        print(f"  same controls in every trace of both arms: {controls == {True}}")
        spent = statistics.median(r_["publish"] for r_ in runs[True])
        share = statistics.median(r_["publish"] / r_["wall"] for r_ in runs[True])
        print(f"  in the run's thread, handing {first['published']} messages to the stream: median {spent * 1e3:.2f} ms "
              f"per trace = {100 * share:.3f} % of the trace")
        one, start_stop = per_message(args.messages)
        print(f"one /pom message, no client ({args.messages} publishes, best of 3): {one * 1e6:.2f} us; "
              f"server start + stop: {start_stop * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
