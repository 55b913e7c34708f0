"""What scripts and tools read: --json summaries on stdout, shell completion, and where a log
was made (git commit, command line, platform) in /run and as an MCAP metadata record."""

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from selfid_cli.runs import plan as core_app

ROOT = Path(__file__).resolve().parent.parent
LINE = "keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n"


def _git_head():
    if not (ROOT / ".git").exists():
        return None
    got = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    return got.stdout.strip() if got.returncode == 0 else None


@pytest.mark.slow
def test_trace_json_on_stdout_is_one_json_object_a_pipe_reads(tmp_path):
    """`selfid trace square --session S --json | python -c 'import json,sys; json.load(sys.stdin)'`,
    on the simulated hand (a new session: --create, 8 initial actions)."""
    selfid = shlex.join([sys.executable, "-m", "selfid_cli"])
    check = shlex.join([sys.executable, "-c", "import json,sys; d = json.load(sys.stdin); print(d['status'])"])
    session = shlex.quote(str(tmp_path / "s"))
    got = subprocess.run(["bash", "-c", f"set -o pipefail; {selfid} trace square --session {session} --create "
                          f"--initial 8 --json | tee stdout.txt | {check}"], capture_output=True, text=True, cwd=tmp_path)
    assert got.returncode == 0, got.stderr
    assert got.stdout == "finished\n"
    raw = (tmp_path / "stdout.txt").read_text()
    assert raw.count("\n") == 1  # one line: the object, nothing else
    summary = json.loads(raw)
    assert summary["status"] == "finished" and Path(summary["log"]).is_file()
    assert summary["metrics"]["keypoints_total"] == 9 and summary["run"]["command"] == "trace"
    assert summary["run"]["name"] in summary["log"] and summary["signal"] is None


def test_json_on_explore_transfer_and_report(toy, tmp_path, cli):
    traj = tmp_path / "line.yaml"
    traj.write_text(LINE)
    code, out, _err = cli("explore", "--session", tmp_path / "a", "--backend", "toy", "--initial", "8", "--json")
    assert code == 0
    explored = json.loads(out)
    assert explored["status"] == "finished" and explored["metrics"]["explore_actions"] == 8
    code, out, _err = cli("transfer", traj, "--from", tmp_path / "a", "--session", tmp_path / "b", "--object",
                          "apple", "--backend", "toy", "--json")
    assert code == 0
    moved = json.loads(out)
    assert moved["status"] == "finished" and moved["run"]["command"] == "transfer"
    code, out, _err = cli("report", tmp_path / "a", tmp_path / "b", "--out", tmp_path / "r", "--json")
    assert code == 0
    written = json.loads(out)
    assert written["written"] and all(Path(p).is_file() for p in written["written"]) and written["notes"] == []


@pytest.mark.slow
def test_shell_completion_is_on(cli):
    code, out, _err = cli("--show-completion", "bash")
    assert code == 0 and "_selfid_completion" in out
    env = dict(os.environ, _SELFID_COMPLETE="complete_bash", COMP_WORDS="selfid trace --live", COMP_CWORD="2")
    got = subprocess.run([sys.executable, "-m", "selfid_cli"], env=env, capture_output=True, text=True)
    assert got.returncode == 0 and got.stdout.split() == ["--live", "--live-wait"]


def test_a_log_says_where_it_was_made_in_run_and_as_mcap_metadata(toy, tmp_path):
    traj = tmp_path / "line.yaml"
    traj.write_text(LINE)
    out = core_app.trace(str(traj), str(tmp_path / "s"), backend="toy", initial=8, seed=5, create=True)
    with open(out.log, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        run = next(json.loads(m.data) for _s, ch, m in reader.iter_messages(topics=["/run"]))
    origin = run["info"]["origin"]
    assert origin["argv"] == sys.argv and origin["platform"] and origin["python"]
    assert origin["git_commit"] == _git_head()  # None when the tests do not run from a checkout
    assert set(meta) == {"selfid"}
    m = meta["selfid"]
    assert m["command"] == "trace" and m["seed"] == "5" and m["backend"] == "toy" and m["run"] == run["info"]["run"]
    assert m["git_commit"] == (origin["git_commit"] or "") and m["command_line"] == shlex.join(sys.argv)
    assert m["platform"] == origin["platform"] and m["selfid_version"] == run["info"]["versions"]["selfid"]
