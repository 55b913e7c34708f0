"""What --live costs, with no client and with one receiving everything, against a baseline in the same run.

Whole simulated traces (the README's: the square on the orange cube, from a session explored
with 20 actions), each from a fresh copy of the same explored session, in turn without the live
stream, with it and no client, and with it and a WebSocket client (foxglove.websocket.v1, in a
process of its own, as a viewer is) subscribed to every channel (the order rotated each round, so drift on a loaded machine falls
on every arm); the live runs include starting and stopping the server, as a command does (with a
client: from its subscription on, to the server's stop, which waits for it to have been sent
everything). Prints, for each arm, the median
wall time and the median CPU time of the process (all its threads: the server's too), and the ratios to the baseline, medians of the rounds' paired ratios (the bound:
under 1.05); checks that every arm executed the same controls and that the client received
every message. Then the direct cost: the time the run's thread spends handing messages to the
stream, and one message's cost with no client.

Wall time is what the bound is about, but on a loaded machine it varies by tens of percent
between identical runs; CPU time and the direct cost are the steadier figures there.

    .venv/bin/python benchmarks/live_overhead.py [--repeats 12] [--trajectory square] [--object orange_cube]

Needs the extra 'live' (websockets).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from selfid_cli.logs.live import LiveStream
from selfid_cli.logs.writer import CHANNELS, read_log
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


CLIENT = r"""
import json, struct, sys
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect
with connect(sys.argv[1], subprotocols=["foxglove.websocket.v1"], max_size=None) as ws:
    channels = []
    while not channels:
        m = json.loads(ws.recv())
        channels = [c["id"] for c in m.get("channels", [])] if m["op"] == "advertise" else []
    ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": i, "channelId": c} for i, c in enumerate(channels)]}))
    print("subscribed", flush=True)
    received = 0
    try:
        while True:
            m = ws.recv()
            if isinstance(m, bytes) and m[0] == 1 and struct.unpack_from("<I", m, 1)[0] < len(channels):
                received += 1
    except ConnectionClosed:
        print(received, flush=True)
"""


class Client:
    """A viewer in a process of its own (its work is not the run's): subscribes to every channel
    and counts the messages it receives until the server closes."""

    def __init__(self, url: str):
        self.proc = subprocess.Popen([sys.executable, "-c", CLIENT, url], stdout=subprocess.PIPE, text=True)
        assert self.proc.stdout is not None and self.proc.stdout.readline() == "subscribed\n"

    def received(self) -> int:
        out, _ = self.proc.communicate(timeout=60)
        return int(out)


ARMS = ("base", "live", "client")


def one_trace(template: Path, where: Path, trajectory: str, arm: str) -> dict:
    shutil.copytree(template, where)
    t0, c0 = time.perf_counter(), time.process_time()
    timed, client = None, None
    if arm != "base":
        with LiveStream(0, backlog=100_000) as stream:
            if arm == "client":  # timed from its subscription on (the viewer's start is not the run's)
                client = Client(stream.url)
                stream.wait_until(lambda topics: len(topics) == len(CHANNELS), 60)
                t0, c0 = time.perf_counter(), time.process_time()
            timed = Timed(stream)
            out = app.trace(trajectory, str(where), live=timed)
    else:
        out = app.trace(trajectory, str(where))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    log = read_log(out.log)
    return {"wall": wall, "cpu": cpu, "controls": log["control"], "messages": sum(len(v) for v in log.values()),
            "publish": timed.spent if timed else 0.0, "published": timed.count if timed else 0,
            "received": client.received() if client else None}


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
        runs: dict[str, list[dict]] = {arm: [] for arm in ARMS}
        for i in range(args.repeats):
            for arm in ARMS[i % 3:] + ARMS[:i % 3]:
                runs[arm].append(one_trace(template, d / f"r{i}-{arm}", args.trajectory, arm))
        controls = {r_["controls"] == runs["base"][0]["controls"] for arm in runs.values() for r_ in arm}
        first = runs["live"][0]
        print(f"trace {args.trajectory} on {args.object} (sim), {args.repeats} traces each arm, rotated; "
              f"{len(first['controls'])} actions, {first['messages']} log messages per trace")
        for k, name in (("wall", "wall time"), ("cpu", "CPU time (process)")):
            b = statistics.median(r_[k] for r_ in runs["base"])
            line = f"  {name:19s} without --live {b:6.3f} s"
            for arm, what in (("live", "no client"), ("client", "a client")):
                lv = statistics.median(r_[k] for r_ in runs[arm])
                paired = statistics.median(y[k] / x[k] for x, y in zip(runs["base"], runs[arm]))
                line += f" | --live, {what} {lv:6.3f} s, paired ratio {paired:.4f}"
            print(line + "   (bound < 1.05)")
        for arm in ARMS:
            print(f"  spread of wall time, {arm:6s}: {min(r_['wall'] for r_ in runs[arm]):.3f} .. "
                  f"{max(r_['wall'] for r_ in runs[arm]):.3f} s")
        print(f"  same controls in every trace of every arm: {controls == {True}}")
        print(f"  the client received every message of every trace: "
              f"{all(r_['received'] == r_['messages'] for r_ in runs['client'])}")
        for arm in ("live", "client"):
            spent = statistics.median(r_["publish"] for r_ in runs[arm])
            share = statistics.median(r_["publish"] / r_["wall"] for r_ in runs[arm])
            print(f"  {arm:6s}: in the run's thread, handing {first['published']} messages to the stream: median "
                  f"{spent * 1e3:.2f} ms per trace = {100 * share:.3f} % of the trace")
        one, start_stop = per_message(args.messages)
        print(f"one /pom message, no client ({args.messages} publishes, best of 3): {one * 1e6:.2f} us; "
              f"server start + stop: {start_stop * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
