"""Nothing lost, nothing misreported: a killed explore keeps its actions, SIGTERM and SIGHUP stop
like Ctrl-C, a failed save is one line and never 'finished', the lock comes before any read, a
model must fit the session it is in."""

import errno
import json
import os
import signal

import blocking
import numpy as np
import pytest
from mcap.reader import make_reader

from selfid_cli.logs.writer import read_log
from selfid_cli.store import durable as storage
from selfid_cli.store.journal import JOURNAL, read_points
from selfid_cli.store.session import Session


def _actions_in_log(path, phases=("explore", "adapt")) -> int:
    """Actions of these phases a log shows made: a control with the observation after it."""
    data = read_log(path)
    controls = [c for c in data.get("control", []) if c["phase"] in phases]
    observed = {o["t"] for o in data.get("observation", [])}
    return sum(1 for c in controls if c["t"] + 1 in observed)


def _explore_actions_in_log(path) -> int:
    """Exploratory (and adapting) actions a log shows made."""
    return _actions_in_log(path)


def test_a_killed_explore_keeps_every_action_it_made(toy, tmp_path, cli):
    cfg, marker = blocking.toy_config(tmp_path, block_after=7)
    s = tmp_path / "s"
    proc = blocking.start(["explore", "--session", s, "--config", cfg, "--initial", "12", "-q"], marker)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    log = s / "runs" / "001-explore.mcap"
    assert _explore_actions_in_log(log) == 6  # the 7th was in flight
    sess = Session.open(s)
    assert sess.manifest["runs"][-1]["status"] == "crashed" and sess.load_model() is None
    d = sess.load_dataset()
    assert len(d) == 6 and [p.run for p in read_points(s / JOURNAL, 2)] == [1] * 6
    # the points are the ones the log shows: control as applied, observed motion
    data = read_log(log)
    z = np.array([o["z_mm"] for o in data["observation"]])
    assert np.array_equal(d.U, np.array([c["applied"] for c in data["control"][:6]]))
    assert np.allclose(d.dZ, np.diff(z, axis=0)[:6], rtol=0, atol=1e-12)
    # the next command finds them, fits on them and its own, and counts none twice
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
    assert code == 0, out + err
    sess = Session.open(s)
    assert len(sess.load_dataset()) == 10 and sess.load_model().n_points_ == 10
    assert sess.manifest["artifacts"]["dataset.npz"]["journal_lines"] == 10 and not sess.unsaved_points()
    events = read_log(s / "runs" / "002-explore.mcap")["event"]
    (rec,) = [e for e in events if e["kind"] == "dataset_recovered"]
    assert rec["data"] == {"points": 6, "runs": [1]}


def test_a_trace_on_recovered_points_refits_first(toy, tmp_path, cli):
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    s = tmp_path / "s"
    code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "6", "-q")
    assert code == 0, out + err
    cfg, marker = blocking.toy_config(tmp_path, block_after=4)
    proc = blocking.start(["explore", "--session", s, "--config", cfg, "--initial", "6", "-q"], marker)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [1.5, 0.0]\n")
    code, out, err = cli("trace", line, "--session", s, "--config", plain, "-q")
    assert code == 0, out + err
    fitted = [e for e in read_log(s / "runs" / "003-trace.mcap")["event"] if e["kind"] == "model_fitted"]
    assert [e["data"]["points"] for e in fitted] == [9]  # 6 saved + the 3 the killed run made


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
@pytest.mark.parametrize("command", ["explore", "trace"])
def test_sigterm_and_sighup_stop_like_ctrl_c(toy, tmp_path, cli, sig, code, command):
    s = tmp_path / "s"
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    if command == "trace":
        c, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "6", "-q")
        assert c == 0, out + err
    cfg, marker = blocking.toy_config(tmp_path, block_after=5)
    args = ["explore", "--session", s, "--config", cfg, "--initial", "10", "-q"] if command == "explore" else \
        ["trace", "spiral", "--session", s, "--config", cfg, "-q"]
    proc = blocking.start(args, marker)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == code, out + err
    assert "status    interrupted" in out and "Traceback" not in err
    sess = Session.open(s)
    run = sess.manifest["runs"][-1]
    assert run["status"] == "interrupted" and signal.Signals(sig).name in run["metrics"]["reason"]
    log = s / run["log"]
    with open(log, "rb") as f:  # the log was finished: the seeking reader opens it
        assert make_reader(f).get_summary() is not None
    assert read_log(log)["summary"][0]["status"] == "interrupted"
    before = 6 if command == "trace" else 0
    # explore: its 4 actions before the signal; trace: its MPC steps (they join the data online)
    made = 4 if command == "explore" else _actions_in_log(log, ("mpc",))
    assert made > 0 and len(sess.load_dataset()) == before + made
    assert not sess.unsaved_points()  # saved in dataset.npz, not only in the journal


def test_a_signal_while_saving_waits_for_the_save_and_is_reported(toy, tmp_path, cli, monkeypatch):
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    real = Session.save_model

    def save_and_get_interrupted(self, *a, **kw):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C lands in the middle of the save
        real(self, *a, **kw)
    monkeypatch.setattr(Session, "save_model", save_and_get_interrupted)
    code, out, err = cli("explore", "--session", tmp_path / "s", "--config", plain, "--initial", "6", "-q")
    assert code == 130, out + err
    assert "status    finished" in out and "Ctrl-C after the run was saved (as finished)" in err
    sess = Session.open(tmp_path / "s")
    assert sess.manifest["runs"][-1]["status"] == "finished" and sess.load_model().n_points_ == 6


def _full(name):
    """atomic_write_bytes failing with ENOSPC for the file called ``name``."""
    real = storage.atomic_write_bytes

    def write(path, data):
        if os.path.basename(path) == name:
            with storage.writing(path):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(path, data)
    return write


@pytest.mark.parametrize("failing", ["model.npz", "dataset.npz", "dataset.journal", "log"])
def test_a_full_disk_is_one_line_and_never_finished(toy, tmp_path, cli, monkeypatch, failing):
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    s = tmp_path / "s"
    code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "6", "-q")
    assert code == 0, out + err
    old_model = (s / "model.npz").read_bytes()
    if failing == "dataset.journal":
        real_write = os.write
        monkeypatch.setattr(os, "write", lambda fd, data: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left on device"))
                            if data.startswith(b'{"run"') else real_write(fd, data))
    elif failing == "log":
        from selfid_cli.logs.writer import McapLog
        monkeypatch.setattr(McapLog, "flush", lambda self: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left on device")))
    else:
        monkeypatch.setattr("selfid_cli.store.session.atomic_write_bytes", _full(failing))
    code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
    monkeypatch.undo()
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 1 and len(lines) == 1 and "No space left on device" in lines[0], out + err
    assert lines[0].startswith("selfid: error: ") and "Traceback" not in out + err
    sess = Session.open(s)
    run = sess.manifest["runs"][-1]
    assert run["status"] == "failed", run
    model = sess.load_model()
    assert model is not None and model.n_points_ == 6 and (s / "model.npz").read_bytes() == old_model
    # whatever was made and recorded is still there for the next command
    assert len(sess.load_dataset()) >= 6


def test_the_session_is_read_only_once_it_is_locked(toy, tmp_path, cli, monkeypatch):
    """Two explores on one session: the second starts while the first waits for the lock. Had it
    read the dataset before locking, it would save its own points over the first one's."""
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    s = tmp_path / "s"
    code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "6", "-q")
    assert code == 0, out + err
    real_lock = Session.lock
    state = {"nested": False}

    def lock(self):
        if not state["nested"]:  # the outer explore is about to lock: another one gets in first
            state["nested"] = True
            c, o, e = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
            assert c == 0, o + e
        return real_lock(self)
    monkeypatch.setattr(Session, "lock", lock)
    code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "5", "-q")
    assert code == 0, out + err
    assert len(Session.open(s).load_dataset()) == 6 + 4 + 5


def test_a_model_from_another_setup_is_refused_even_with_its_hash(toy, tmp_path, cli):
    """A model of 3-D POM motions (the paper variant) swapped into a 2-D session, its hash updated
    in the manifest: the hash matches, the setup does not."""
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    two, three = tmp_path / "two", tmp_path / "three"
    for s, variant in ((two, "default"), (three, "paper")):
        code, out, err = cli("explore", "--session", s, "--config", plain, "--variant", variant, "--initial", "6", "-q")
        assert code == 0, out + err
    (two / "model.npz").write_bytes((three / "model.npz").read_bytes())
    m = json.loads((two / "manifest.json").read_text())
    m["artifacts"]["model.npz"]["sha256"] = storage.sha256((two / "model.npz").read_bytes())
    (two / "manifest.json").write_text(json.dumps(m))
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [1.5, 0.0]\n")
    code, out, err = cli("trace", line, "--session", two, "-q")
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and len(lines) == 1 and "3-D POM motions, but the session is 2 controls and 2-D" in lines[0], err
    assert len(Session.open(two).manifest["runs"]) == 1


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_a_signal_while_the_process_exits_after_a_finished_run_exits_like_a_stop(toy, tmp_path, sig, code):
    """The window after the command ended (run saved, summary printed) while the interpreter shuts
    down: an atexit hook announces it on stdout and waits on stdin, the test signals it there."""
    import subprocess
    import sys
    cfg, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    s = tmp_path / "s"
    hook = ("import atexit, sys, toybackend\n"
            "def wait():\n"
            "    print('EXITING', flush=True); sys.stdin.readline()\n"
            "atexit.register(wait)\n"
            "from selfid_cli.cli.main import main; main()\n")
    proc = subprocess.Popen([sys.executable, "-c", hook, "explore", "--session", str(s), "--config", str(cfg),
                             "--initial", "6", "-q"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=blocking.env(), text=True)
    lines = []
    for line in proc.stdout:  # the summary, then the hook's line: the process is exiting
        lines.append(line)
        if line.strip() == "EXITING":
            break
    assert lines and lines[-1].strip() == "EXITING", "".join(lines) + proc.stderr.read()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, "".join(lines) + out + err
    assert f"{signal.Signals(sig).name} while exiting" in err and "Traceback" not in err
    assert Session.open(s).manifest["runs"][-1]["status"] == "finished"
    assert len(Session.open(s).load_dataset()) == 6


def _files(folder):
    """Every file of a session and its bytes (the lock file aside: each command writes its pid there)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != ".lock"}


@pytest.mark.parametrize("failure, code", [("user", 2), ("fault", 1)])
def test_a_setup_that_fails_leaves_no_run_and_no_new_session(toy, tmp_path, cli, failure, code):
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text(f"backend: toy\ntoy: {{fail_at_start: {failure}}}\n{blocking.FAST}")
    c, out, err = cli("explore", "--session", tmp_path / "new" / "s", "--config", broken, "--initial", "4", "-q")
    lines = err.strip().splitlines()
    assert c == code and len(lines) == 1 and "toy:" in lines[0] and "Traceback" not in err, out + err
    assert not out.strip()  # no summary: there was no run
    assert not (tmp_path / "new").exists()  # the folder it would have made, parents too
    (tmp_path / "empty").mkdir()  # a folder given empty stays, empty
    c, out, err = cli("trace", "square", "--create", "--session", tmp_path / "empty", "--config", broken, "-q")
    assert c == code and list((tmp_path / "empty").iterdir()) == [], out + err
    s = tmp_path / "s"
    c, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
    assert c == 0, out + err
    before = _files(s)
    for args in (["explore", "--session", s, "--initial", "4"], ["trace", "square", "--session", s]):
        c, out, err = cli(*args, "--config", broken, "-q")
        assert c == code and len(err.strip().splitlines()) == 1 and not out.strip(), out + err
        assert _files(s) == before  # the session as it was: no run, no log, nothing rewritten


def test_a_start_grasp_that_does_not_hold_is_a_run_of_its_own(toy, tmp_path, cli):
    """Not a setup failure but an outcome (the simulated start grasp, which a sweep counts): recorded."""
    broken = tmp_path / "broken.yaml"
    broken.write_text(f"backend: toy\ntoy: {{fail_at_start: grasp}}\n{blocking.FAST}")
    c, out, err = cli("explore", "--session", tmp_path / "s", "--config", broken, "--initial", "4", "-q")
    assert c == 1 and "status    grasp_lost (toy: the start grasp did not hold (test))" in out, out + err
    run = Session.open(tmp_path / "s").manifest["runs"][-1]
    assert run["status"] == "grasp_lost" and read_log(tmp_path / "s" / run["log"])["summary"][0]["status"] == "grasp_lost"
