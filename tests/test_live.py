"""The live view (--live): the stream carries exactly what the log gets, and never changes the run.

The WebSocket tests use a real client (the websockets package) offering each of the protocol's
two names, against the server on 127.0.0.1, port 0 (a free one), and the toy backend. Nothing
is timed: each step waits for an event (the client's advertisements, the server's
subscriptions, the last message, a line the command prints).
"""

import importlib.util
import json
import socket
import struct
import threading
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from selfid_cli.core.records import ControlRecord, Phase
from selfid_cli.logs.writer import CHANNELS, iter_log, read_log
from selfid_cli.runs import plan as core_app
from selfid_cli.store.session import Session

LINE = "keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n"
ROOT = Path(__file__).resolve().parent.parent
LAYOUT = ROOT / "configs" / "foxglove" / "selfid-live.json"
WAIT = 60.0  # seconds: a bound on waiting for an event, never a sleep


@pytest.fixture
def traj(tmp_path):
    f = tmp_path / "line.yaml"
    f.write_text(LINE)
    return str(f)


def _trace(traj, session, **kw):
    return core_app.trace(traj, str(session), backend="toy", initial=8, seed=5, create=True, **kw)


def _mcap(path):
    """The file's channels {topic: (encoding, schema name, schema encoding, schema)} and its
    messages [(topic, log time, bytes)] in the order they were written."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.topic: (c.message_encoding, summary.schemas[c.schema_id].name,
                              summary.schemas[c.schema_id].encoding, summary.schemas[c.schema_id].data.decode())
                    for c in summary.channels.values()}
        msgs = [(ch.topic, m.log_time, m.data) for _s, ch, m in reader.iter_messages(log_time_order=False)]
    return channels, msgs


class _Mirror:
    def __init__(self):
        self.got = []

    def publish(self, topic, log_time_ns, data):
        self.got.append((topic, log_time_ns, data))


def test_the_logs_mirror_is_handed_every_message_as_written(toy, traj, tmp_path):
    mirror = _Mirror()
    out = _trace(traj, tmp_path / "s", live=mirror)
    assert out.status == "finished"
    _channels, msgs = _mcap(out.log)
    assert mirror.got == msgs
    assert {t for t, _, _ in msgs} >= {"/run", "/control", "/pom", "/trajectory", "/mpc/best", "/log", "/summary"}


def test_reference_messages_carry_gamma(toy, traj, tmp_path):
    out = _trace(traj, tmp_path / "s")
    refs = read_log(out.log)["reference"]
    assert refs and all(r["gamma_mm"] == 2.0 for r in refs)  # loop.gamma's default


# -- a Foxglove WebSocket client ------------------------------------------------------------

class Client(threading.Thread):
    """Connects, takes the channel advertisements, subscribes to every channel and collects the
    messages (topic, log time, bytes) until one satisfies ``until(topic, message)`` (default: the
    run's summary); then it disconnects."""

    def __init__(self, url, until=lambda topic, message: topic == "/summary", subprotocol="foxglove.sdk.v1"):
        super().__init__(daemon=True)
        self.url, self.until, self.offered = url, until, subprotocol
        self.subprotocol: str | None = None
        self.advertised: dict[str, dict] = {}
        self.messages: list[tuple[str, int, bytes]] = []
        self.subscribed, self.done = threading.Event(), threading.Event()
        self.error: BaseException | None = None

    def run(self):
        from websockets.exceptions import ConnectionClosedOK
        from websockets.sync.client import connect
        try:
            with connect(self.url, subprotocols=[self.offered], open_timeout=WAIT, max_size=None) as ws:
                self.subprotocol = ws.subprotocol
                by_id = {}
                while len(by_id) < len(CHANNELS):
                    m = json.loads(ws.recv(timeout=WAIT))
                    if m["op"] == "advertise":
                        by_id.update({c["id"]: c for c in m["channels"]})
                self.advertised = {c["topic"]: c for c in by_id.values()}
                ids = list(by_id)
                subs = {i: by_id[cid]["topic"] for i, cid in enumerate(ids)}
                ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": i, "channelId": cid} for i, cid in enumerate(ids)]}))
                self.subscribed.set()
                while True:
                    try:
                        m = ws.recv(timeout=WAIT)
                    except ConnectionClosedOK:  # the server stopped, the command having ended
                        return
                    if isinstance(m, bytes) and m[0] == 1:  # message data: op, subscription id, log time
                        sub, ns = struct.unpack_from("<IQ", m, 1)
                        self.messages.append((subs[sub], ns, bytes(m[13:])))
                        if self.until(subs[sub], json.loads(m[13:])):
                            return
        except BaseException as exc:  # handed to the test
            self.error = exc
        finally:
            self.subscribed.set()
            self.done.set()


def _everything(topics):
    return topics == set(CHANNELS)


def _nothing(topics):
    return not topics


@pytest.fixture
def live():
    pytest.importorskip("websockets", reason="the live view needs the extra 'live' (websockets)")
    from selfid_cli.logs.live import LiveStream
    with LiveStream(0, backlog=100_000) as stream:  # a backlog the whole run fits in: no drops
        yield stream


SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]


def _join(stream, **kw):
    client = Client(stream.url, **kw)
    client.start()
    assert client.subscribed.wait(WAIT) and client.error is None, client.error
    assert stream.wait_until(_everything, WAIT)  # the server routes every channel to it now
    return client


@pytest.mark.parametrize("subprotocol", SUBPROTOCOLS)
def test_a_websocket_client_receives_the_logs_channels_and_messages(toy, traj, tmp_path, live, subprotocol):
    client = _join(live, subprotocol=subprotocol)
    assert client.subprotocol == subprotocol  # the name it offered is the one agreed
    out = _trace(traj, tmp_path / "s", live=live)
    assert out.status == "finished"
    assert client.done.wait(WAIT) and client.error is None, client.error
    channels, msgs = _mcap(out.log)
    advertised = {t: (c["encoding"], c["schemaName"], c["schemaEncoding"], c["schema"])
                  for t, c in client.advertised.items()}
    assert advertised == channels  # the same topics, encodings and schemas
    assert client.messages == msgs  # every message, in order, same bytes, same log time
    assert channels["/pom"][1] == "foxglove.PoseInFrame" and channels["/log"][1] == "foxglove.Log"


def _comparable(log):
    """What a run did, without its times and paths: controls, observations, references, plans, events."""
    return {"control": log["control"], "observation": log["observation"], "reference": log["reference"],
            "best": [m["poses"] for m in log["mpc/best"]], "trajectory": [m["poses"] for m in log["trajectory"]],
            "event": log["event"]}


def test_a_late_client_and_a_leaving_client_change_nothing(toy, traj, tmp_path, live):
    base = _trace(traj, tmp_path / "base")

    def first_mpc_control(topic, message):
        return topic == "/control" and message["phase"] == "mpc"

    early = _join(live, until=first_mpc_control)  # leaves once it has the first MPC step's control
    late = None
    mpc_steps = 0

    def progress(rec):  # runs in the run's thread, after the record is logged (and streamed)
        nonlocal late, mpc_steps
        if isinstance(rec, ControlRecord) and rec.phase == Phase.MPC:
            mpc_steps += 1
            if mpc_steps == 1:  # the early client leaves
                assert early.done.wait(WAIT) and live.wait_until(_nothing, WAIT)
            elif mpc_steps == 3:  # a late one joins
                late = _join(live)

    out = _trace(traj, tmp_path / "live", live=live, progress=progress)
    assert out.status == base.status == "finished"
    assert late is not None and late.done.wait(WAIT) and late.error is None and early.error is None

    # the run is the same as without any client: its log and its saved dataset
    assert _comparable(read_log(out.log)) == _comparable(read_log(base.log))
    d_live, d_base = Session.open(tmp_path / "live").load_dataset(), Session.open(tmp_path / "base").load_dataset()
    assert np.array_equal(d_live.U, d_base.U) and np.array_equal(d_live.dZ, d_base.dZ)

    _channels, msgs = _mcap(out.log)
    controls = [i for i, (t, _, data) in enumerate(msgs) if t == "/control" and json.loads(data)["phase"] == "mpc"]
    # the early client got everything up to its leaving, and nothing after
    assert early.messages == msgs[:controls[0] + 1]
    # the late one: the run and the reference path (written before it came, sent again to it),
    # and everything from the record after the one it joined at, to the end, in order. Where the
    # two resent messages fall among the others is the SDK's to decide (on a loaded machine one
    # observation has been seen to arrive first), so they are checked apart.
    first = {t: (ns, data) for t, ns, data in msgs if t in ("/run", "/trajectory")}
    assert sorted(m for m in late.messages if m[0] in first) == sorted((t, *v) for t, v in first.items())
    assert [m for m in late.messages if m[0] not in first] == msgs[controls[2] + 1:]


def test_live_on_a_port_in_use_is_one_line_and_nothing_is_written(toy, traj, tmp_path, cli):
    pytest.importorskip("websockets", reason="the live view needs the extra 'live' (websockets)")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code, out, err = cli("trace", traj, "--session", tmp_path / "s", "--create", "--backend", "toy",
                             "--initial", "8", "-q", "--live", port)
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0 and f"port {port} is in use" in err
    assert not (tmp_path / "s").exists()


def test_live_from_the_command_line_shows_the_address_and_bad_input_stays_one_line(toy, traj, tmp_path, cli):
    pytest.importorskip("websockets", reason="the live view needs the extra 'live' (websockets)")
    code, out, err = cli("trace", traj, "--session", tmp_path / "s", "--create", "--backend", "toy",
                         "--initial", "8", "-q", "--live", "0")
    assert code == 0 and "status    finished" in out
    assert err.startswith("live      ws://127.0.0.1:") and err.count("\n") == 1
    code, out, err = cli("trace", tmp_path / "missing.yaml", "--session", tmp_path / "s", "--live")
    assert code == 2 and err.count("\n") == 1 and err.startswith("selfid: error: ")


def test_live_without_websockets_is_one_line(toy, traj, tmp_path, cli, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "websockets.asyncio.server", None)  # as if not installed: import fails
    code, out, err = cli("explore", "--session", tmp_path / "s", "--backend", "toy", "--initial", "8", "--live")
    assert code == 2 and out == ""
    assert err.strip() == "selfid: error: --live needs the websockets package: pip install 'selfid[live]'"
    assert not (tmp_path / "s").exists()


def test_a_client_offering_neither_name_is_refused_quietly(live, capfd):
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect
    for offered in (["foxglove.websocket.v2"], None):
        with pytest.raises(InvalidStatus) as exc:
            connect(live.url, subprotocols=offered, open_timeout=WAIT)
        assert exc.value.response.status_code == 400
    assert live.refused == 2
    client = _join(live, subprotocol="foxglove.websocket.v1")  # the server still serves
    assert client.error is None
    out, err = capfd.readouterr()  # the process's own stderr, at the file descriptor
    assert err == "" and out == ""


# -- the command line, in a process of its own: what a user sees ----------------------------

RUN_WITH_TOY = ("import sys, toybackend; from selfid_cli.plants import registry; registry.register(toybackend.TOY); "
                "from selfid_cli.cli.main import main; sys.argv[0] = 'selfid'; main()")


def _selfid(*args):
    import os
    import subprocess
    import sys
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tests"))
    return subprocess.Popen([sys.executable, "-c", RUN_WITH_TOY, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.slow
def test_live_wait_holds_the_run_until_a_client_subscribes_and_each_name_gets_every_message(traj, tmp_path):
    pytest.importorskip("websockets", reason="the live view needs the extra 'live' (websockets)")
    proc = _selfid("trace", traj, "--session", tmp_path / "s", "--create", "--backend", "toy", "--initial", "8",
                   "--seed", "5", "-q", "--live", "0", "--live-wait", WAIT)
    try:
        url = proc.stderr.readline().split()[1]  # live      ws://127.0.0.1:PORT  (...)
        assert proc.stderr.readline().startswith("live      waiting for a client to subscribe")
        # the run is held: the log holds its /run only, and nothing has been streamed
        clients = [Client(url, until=lambda topic, message: False, subprotocol=p) for p in SUBPROTOCOLS]
        clients[0].start()
        assert clients[0].subscribed.wait(WAIT) and clients[0].error is None, clients[0].error
        assert proc.stderr.readline() == "live      a client subscribed; the run starts\n"
        clients[1].start()  # the second joins while the run goes on: it may miss the start
        out, err = proc.communicate(timeout=WAIT)
    finally:
        proc.kill()
    assert proc.returncode == 0 and "status    finished" in out and err == ""
    for c in clients:  # each read until the server closed, after the command had ended
        assert c.done.wait(WAIT) and c.error is None, c.error
    log = next((tmp_path / "s" / "runs").glob("*-trace.mcap"))
    _channels, msgs = _mcap(log)
    assert clients[0].subprotocol == "foxglove.sdk.v1" and clients[1].subprotocol == "foxglove.websocket.v1"
    assert clients[0].messages == msgs  # every message of the run, from its /run on, as the log has them
    late = clients[1].messages
    assert late and late[-1] == msgs[-1] and all(m in msgs for m in late)  # the end, whatever it joined at


def test_live_wait_without_a_client_runs_after_its_timeout(toy, traj, tmp_path, cli):
    pytest.importorskip("websockets", reason="the live view needs the extra 'live' (websockets)")
    code, out, err = cli("trace", traj, "--session", tmp_path / "s", "--create", "--backend", "toy",
                         "--initial", "8", "-q", "--live", "0", "--live-wait", "0.2")
    assert code == 0 and "status    finished" in out
    assert err.splitlines()[1:] == ["live      waiting for a client to subscribe (at most 0.2 s)",
                                    "live      no client after 0.2 s; the run starts without one"]
    for bad in ("inf", "nan", "-1"):
        code, out, err = cli("trace", traj, "--session", tmp_path / "s", "--live-wait", bad)
        assert code == 2 and out == "" and err.count("\n") == 1 and "--live-wait" in err, err


# -- the shipped layout ---------------------------------------------------------------------

def _renderer():
    spec = importlib.util.spec_from_file_location("render_layout", ROOT / "scripts" / "render_layout.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _reads(layout):
    """(panel, message path or topic) for everything the layout's panels read."""
    for pid, cfg in layout["configById"].items():
        kind = pid.split("!")[0]
        if kind in ("Plot", "StateTransitions"):
            for series in cfg["paths"]:
                yield pid, series["value"]
                if series.get("xValuePath"):
                    yield pid, series["xValuePath"]
            if cfg.get("xAxisPath"):
                yield pid, cfg["xAxisPath"]["value"]
        elif kind == "3D":
            yield from ((pid, topic) for topic in cfg["topics"])
        elif kind == "RosOut":
            yield pid, cfg["topicToRender"]


def _panels(node):
    return [node] if isinstance(node, str) else _panels(node["first"]) + _panels(node["second"])


def test_the_shipped_layout_reads_only_what_the_log_has_and_renders(toy, traj, tmp_path):
    layout = json.loads(LAYOUT.read_text())
    assert sorted(_panels(layout["layout"])) == sorted(layout["configById"])
    r = _renderer()
    out = _trace(traj, tmp_path / "s")
    by_topic = {}
    for topic, _ns, msg in iter_log(out.log):
        by_topic.setdefault(topic, []).append(msg)
    read = {}
    for pid, path in _reads(layout):
        topic, tokens = r.split_path(path)  # a topic of the log, then fields
        assert by_topic.get(topic), f"{pid}: {path}: the log has nothing on {topic}"
        for msg in by_topic[topic]:
            values = r.evaluate(msg, tokens)
            assert values, f"{pid}: {path}"
            if pid.startswith("Plot!"):
                assert all(isinstance(v, (int, float)) for v in values), f"{pid}: {path}: {values}"
        read.setdefault(pid.split("!")[0], set()).add(path)
    # what the view is for: the POM against the reference path and the MPC's chosen rollout
    # (3D, Foxglove's pose schemas), the error over time with gamma, the events
    assert {"/pom", "/trajectory", "/mpc/best"} <= read["3D"]
    assert all(CHANNELS[t] in ("foxglove.PoseInFrame", "foxglove.PosesInFrame") for t in read["3D"])
    assert {"/reference.error_mm", "/reference.gamma_mm"} <= read["Plot"]
    assert read["RosOut"] == {"/log"} and CHANNELS["/log"] == "foxglove.Log"
    png = r.render(LAYOUT, out.log, tmp_path / "view.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
