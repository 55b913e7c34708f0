"""The commands as a user runs them: outputs, exit codes, sessions, logs, bad input."""

import json
import signal
from pathlib import Path

import blocking
import pytest
from mcap.reader import make_reader

from selfid_cli.logs.writer import read_log
from selfid_cli.store.session import Session

LINE = "keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n"




@pytest.fixture
def traj(tmp_path):
    f = tmp_path / "short.yaml"
    f.write_text(LINE)
    return str(f)


@pytest.fixture
def explored(tmp_path, cli):
    s = tmp_path / "sess"
    code, out, err = cli("explore", "--session", str(s), "--object", "orange_cube", "--initial", "8", "-q")
    assert code == 0, out + err
    return s


def test_version_and_help(cli):
    code, out, _ = cli("--version")
    assert code == 0 and out.startswith("selfid ")
    for cmd in ("explore", "trace", "transfer", "report", "sweep"):
        code, out, _ = cli(cmd, "--help")
        assert code == 0 and "Usage" in out


def test_explore_then_trace_writes_a_session_and_a_log(explored, traj, cli):
    code, out, err = cli("trace", traj, "--session", str(explored), "-q")
    assert code == 0, out + err
    assert "keypoints 2/2 reached" in out and "status    finished" in out
    s = Session.open(explored)
    assert [r["command"] for r in s.manifest["runs"]] == ["explore", "trace"]
    assert s.manifest["versions"]["numpy"] and s.manifest["config"]["variant"] == "default"
    for entry in s.manifest["artifacts"].values():
        assert len(entry["sha256"]) == 64
    summary = json.loads((explored / "summary.json").read_text())
    m = summary["runs"][-1]["metrics"]
    # the log, read with the mcap library's own (seeking) reader: every control and observation
    log = explored / s.manifest["runs"][-1]["log"]
    topics = {}
    with open(log, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            topics.setdefault(channel.topic, []).append(json.loads(message.data))
    controls = topics["/control"]
    assert len(controls) == m["actions"] == m["mpc_steps"] + m["adapt_actions"] + m["explore_actions"]
    assert len(topics["/observation"]) == m["actions"] + 1
    assert len(topics["/reference"]) == m["mpc_steps"] and len(topics["/mpc/best"]) == m["mpc_steps"]
    assert sum(c["phase"] == "mpc" for c in controls) == m["mpc_steps"]
    assert [c["t"] for c in controls] == list(range(len(controls)))
    assert topics["/summary"][0]["status"] == "finished"
    kinds = [e["kind"] for e in topics["/event"]]
    assert "trace_started" in kinds and kinds.count("keypoint_reached") == 2 and "trace_finished" in kinds
    assert all(set(p["pose"]["position"]) == {"x", "y", "z"} for p in topics["/pom"])


def test_same_seed_reproduces_a_trace_bit_for_bit(tmp_path, traj, cli):
    logs = []
    for name in ("a", "b"):
        code, out, err = cli("trace", traj, "--session", str(tmp_path / name), "--create", "--initial", "8", "-q",
                             "--seed", "3")
        assert code == 0, out + err
        logs.append(read_log(next((tmp_path / name / "runs").glob("*.mcap"))))
    for topic in ("control", "observation", "reference"):
        assert logs[0][topic] == logs[1][topic]


def test_transfer_starts_without_exploring(explored, traj, tmp_path, cli):
    new = tmp_path / "new"
    code, out, err = cli("transfer", traj, "--from", str(explored), "--session", str(new),
                         "--object", "pill_bottle", "-q")
    assert code == 0, out + err
    assert "0 exploratory" in out
    s = Session.open(new)
    assert s.manifest["provenance"]["source_object"] == "orange_cube"
    assert s.setup["object"] == "pill_bottle"
    source = Session.open(explored)
    provenance = {"transferred_from": str(Path(explored).resolve()), "source_object": "orange_cube",
                  "source_points": len(source.load_dataset()),
                  "source_model_sha256": source.manifest["artifacts"]["model.npz"]["sha256"]}
    assert s.manifest["provenance"] == provenance  # the manifest's and the log's: one record
    info = read_log(new / "runs" / "001-transfer.mcap")["run"][0]["info"]
    assert {k: info[k] for k in provenance} == provenance


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize("case", ["missing_session", "bad_trajectory", "unknown_object", "bad_object_file",
                                  "incompatible_model", "tampered_model", "missing_source", "bad_config"])
def test_bad_input_one_line_exit_2_nothing_overwritten(case, explored, traj, tmp_path, cli):
    before = _snapshot(explored)
    bad = tmp_path / "bad.yaml"
    if case == "missing_session":
        args = ["trace", traj, "--session", str(tmp_path / "nowhere")]
        needle = "no such session"
    elif case == "bad_trajectory":
        bad.write_text("keypoints:\n  - [1, 2]\n  - [oops, 2]\n")
        args = ["trace", str(bad), "--session", str(explored)]
        needle = f"{bad}:3: keypoints[1]: expected finite numbers"
    elif case == "unknown_object":
        args = ["trace", traj, "--session", str(explored), "--object", "teapot"]
        needle = "unknown object 'teapot'"
    elif case == "bad_object_file":
        bad.write_text("name: x\nshape: {type: circle, diameter_mm: 0}\n")
        args = ["explore", "--session", str(explored), "--object", str(bad)]
        needle = f"{bad}:2: shape.diameter_mm: must be > 0"
    elif case == "incompatible_model":
        args = ["trace", traj, "--session", str(explored), "--variant", "paper"]
        needle = "maps 2-D POM motions"
    elif case == "tampered_model":
        model = explored / "model.npz"
        data = model.read_bytes()
        model.write_bytes(data[:100] + bytes([data[100] ^ 1]) + data[101:])
        before = _snapshot(explored)
        args = ["trace", traj, "--session", str(explored)]
        needle = "do not match the hash"
    elif case == "missing_source":
        args = ["transfer", traj, "--from", str(tmp_path / "nowhere"), "--session", str(tmp_path / "t"), "--object", "apple"]
        needle = "no such session"
    else:
        bad.write_text("algorithm:\n  mpc:\n    Q: 0\n")
        args = ["trace", traj, "--session", str(explored), "--config", str(bad)]
        needle = f"{bad}:3: algorithm.mpc.Q: must be >= 1"
    code, out, err = cli(*args)
    assert code == 2
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and needle in lines[0] and lines[0].startswith("selfid: error: "), err
    assert "Traceback" not in out + err
    assert _snapshot(explored) == before
    assert not (tmp_path / "t").exists()


def _blocking_trace(tmp_path, cli):
    """An explored session of the toy backend and a `selfid trace` process on it whose plant,
    after 15 steps, writes a marker and waits: the test signals it at that known point."""
    s = tmp_path / "toy"
    code, out, err = cli("explore", "--session", s, "--backend", "toy", "--initial", "8", "-q")
    assert code == 0, out + err
    cfg, marker = blocking.toy_config(tmp_path, block_after=15)
    proc = blocking.start(["trace", "spiral", "--session", s, "--config", cfg, "-q"], marker)
    return s, proc


def test_a_killed_trace_leaves_a_session_that_opens_and_a_readable_log(toy, tmp_path, cli):
    s, proc = _blocking_trace(tmp_path, cli)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    sess = Session.open(s)  # the manifest is intact; the killed run is marked
    assert sess.manifest["runs"][-1]["status"] == "crashed"
    assert sess.load_model() is not None
    data = read_log(s / "runs" / "002-trace.mcap")
    controls, obs = data["control"], data["observation"]
    assert len(controls) == 14  # every executed step up to the one in flight
    assert len(obs) == len(controls) + 1
    assert [c["t"] for c in controls] == list(range(len(controls)))


def test_ctrl_c_stops_cleanly_log_finished_session_saved(toy, tmp_path, cli):
    s, proc = _blocking_trace(tmp_path, cli)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, out + err
    assert "status    interrupted" in out and "Traceback" not in err
    sess = Session.open(s)
    assert sess.manifest["runs"][-1]["status"] == "interrupted"
    log = s / "runs" / "002-trace.mcap"
    data = read_log(log)
    assert data["summary"][0]["status"] == "interrupted"  # the log was finished
    with open(log, "rb") as f:  # and is a complete MCAP file: the seeking reader opens it
        assert make_reader(f).get_summary() is not None
    assert any(e["kind"] == "interrupted" for e in data["event"])


def test_a_session_in_use_is_refused(explored, traj, cli):
    s = Session.open(explored)
    with s.lock():
        code, out, err = cli("trace", traj, "--session", explored, "-q")
    assert code == 2 and "in use by another selfid command" in err
    assert [r["command"] for r in Session.open(explored).manifest["runs"]] == ["explore"]
