"""Every bad input of issue 14, one group per test: one line naming the problem, exit 2 (1 for a file
that cannot be written), no traceback, nothing written or changed."""

import json
import os
from pathlib import Path

import pytest
from oneline import one_line

from selfid_cli.store import durable as storage
from selfid_cli.store import modelfile


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}




FILES = {
    "huge keypoint": ("traj", "keypoints:\n  - [1.0e+300, 0.0]\n", "bad.yaml:2: keypoints[0]: 1e+300 mm is beyond"),
    "self-referencing anchor": ("traj", "keypoints: &k\n  - *k\n", "bad.yaml:1: not valid YAML: a self-referencing"),
    "tiny waypoint spacing": ("config", "algorithm:\n  loop:\n    waypoint_spacing: 1.0e-9\n",
                              "waypoint_spacing: 1e-09 mm would cut the"),
    "duplicate key in a config": ("config", "algorithm:\n  mpc: {sigma: 0.1}\n  mpc: {sigma: 0.2}\n",
                                  "bad.yaml:3: duplicate key 'mpc'"),
    "duplicate key in a trajectory": ("traj", "keypoints: [[1, 0]]\nkeypoints: [[2, 0]]\n",
                                      "bad.yaml:2: duplicate key 'keypoints'"),
    "duplicate keypoints": ("traj", "keypoints:\n  - [1, 0]\n  - [1, 0]\n",
                            "bad.yaml:3: keypoints[1]: [1, 0] repeats keypoints[0]"),
    "first keypoint at the start": ("traj", "keypoints:\n  - [0, 0]\n  - [1, 0]\n", "repeats the start"),
    "a 1 m object": ("object", "name: slab\nshape: {type: circle, diameter_mm: 1000}\n",
                     "bad.yaml:2: shape: the object is 1000 mm across"),
    "another object under a shipped name": ("object", "name: orange_cube\nshape: {type: circle, diameter_mm: 40}\n",
                                            "bad.yaml:1: name: 'orange_cube' is the name of a shipped object"),
    "duplicate key in an object": ("object", "name: a\nname: b\nshape: {type: circle, diameter_mm: 40}\n",
                                   "bad.yaml:2: duplicate key 'name'"),
    "an experiment whose config file is missing": ("experiment", "name: x\nout: {out}\nconfig: nope.yaml\ngrid:\n"
                                                   "  initial: [6]\n", "bad.yaml:3: config: nope.yaml: file not found"),
    "far away from the palm": ("traj", "keypoints:\n  - [0, 3]\n  - [0, 6]\n  - [0, 9]\n",
                               "trajectory 'bad' leaves the reachable region of 'orange_cube'"),
}


@pytest.mark.parametrize("case", list(FILES))
def test_bad_files(case, tmp_path, cli):
    kind, text, needle = FILES[case]
    bad = tmp_path / "bad.yaml"
    s = tmp_path / "new"
    bad.write_text(text.replace("{out}", str(s)))
    args = {"traj": ["trace", bad, "--session", s, "--create", "-q"],
            "experiment": ["sweep", bad, "-q"],
            "config": ["trace", "square", "--session", s, "--create", "--config", bad, "-q"],
            "object": ["explore", "--session", s, "--object", bad, "-q"]}[kind]
    code, out, err = cli(*args)
    one_line(code, out, err, needle)
    assert not s.exists()


def test_numbers_in_e_notation_are_numbers(tmp_path, cli):
    bad = tmp_path / "cfg.yaml"
    bad.write_text("algorithm:\n  loop:\n    gamma: 1.0e1\n    waypoint_spacing: not-a-number\n")
    code, out, err = cli("trace", "square", "--session", tmp_path / "s", "--create", "--config", bad, "-q")
    one_line(code, out, err, "bad" if False else "cfg.yaml:4: algorithm.loop.waypoint_spacing: expected a number")


OPTIONS = {
    "--create on a file": (["trace", "square", "--session", "{file}", "--create", "-q"],
                           "with --create, --session must be a new (or empty) folder"),
    "sweep --jobs 0": (["sweep", "variants", "--jobs", "0"], "--jobs must be at least 1, got 0"),
    "plant check --rays 0": (["plant", "check", "--rays", "0"], "--rays must be at least 3, got 0"),
    "plant check --steps -1": (["plant", "check", "--steps", "-1"], "--steps must be at least 1, got -1"),
    "hardware check --frames -3": (["hardware", "check", "--frames", "-3"], "--frames must be at least 1, got -3"),
    "explore --initial 1": (["explore", "--session", "{new}", "--initial", "1"], "--initial must be an integer in [2, 10000]"),
    "trace --seed -1": (["trace", "square", "--session", "{new}", "--create", "--seed", "-1"], "--seed must be an integer in [0, "),
}


@pytest.mark.parametrize("case", list(OPTIONS))
def test_bad_options(case, tmp_path, cli):
    args, needle = OPTIONS[case]
    f = tmp_path / "a-file"
    f.write_text("x")
    before = _snapshot(tmp_path)
    code, out, err = cli(*[a.format(file=f, new=tmp_path / "new") for a in args])
    one_line(code, out, err, needle)
    assert _snapshot(tmp_path) == before and not (tmp_path / "new").exists()


def _damage(s: Path, case: str) -> None:
    m = json.loads((s / "manifest.json").read_text())
    if case in ("no runs", "no setup"):
        del m["runs" if case == "no runs" else "setup"]
    elif case == "runs/ is a file":
        for p in (s / "runs").iterdir():
            p.unlink()
        (s / "runs").rmdir()
        (s / "runs").write_text("")
    elif case == "dataset of the wrong shape":
        arrays = modelfile.dataset_arrays((s / "dataset.npz").read_bytes())
        arrays["U"] = arrays["U"][:, :1]
        (s / "dataset.npz").write_bytes(modelfile.dataset_bytes(arrays))
        m["artifacts"]["dataset.npz"]["sha256"] = storage.sha256((s / "dataset.npz").read_bytes())
        (s / "dataset.journal").unlink()
    (s / "manifest.json").write_text(json.dumps(m))


SESSIONS = {
    "no runs": "'runs' is missing or not a list; the manifest is damaged",
    "no setup": "'setup' is missing or not a mapping; the manifest is damaged",
    "runs/ is a file": "runs: not a folder",
    "dataset of the wrong shape": "do not make a dataset of 2 controls",
}


@pytest.mark.parametrize("case", list(SESSIONS))
def test_damaged_sessions(case, toy_session, tmp_path, cli):
    _damage(toy_session, case)
    before = _snapshot(toy_session)
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [1.5, 0.0]\n")
    code, out, err = cli("trace", line, "--session", toy_session, "-q")
    one_line(code, out, err, SESSIONS[case])
    assert _snapshot(toy_session) == before


def test_a_session_that_cannot_be_read(toy_session, tmp_path, cli, monkeypatch):
    """A folder the user may not read (chmod 000; as root, reading is made to fail the same way)."""
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [1.5, 0.0]\n")
    before = _snapshot(toy_session)
    if os.geteuid() == 0:
        real = open

        def deny(path, *a, **kw):
            if Path(path).name == "manifest.json":
                raise PermissionError(13, "Permission denied", str(path))
            return real(path, *a, **kw)
        monkeypatch.setattr("selfid_cli.store.session.open", deny, raising=False)
        code, out, err = cli("trace", line, "--session", toy_session, "-q")
        monkeypatch.undo()
    else:
        toy_session.chmod(0)
        try:
            code, out, err = cli("trace", line, "--session", toy_session, "-q")
        finally:
            toy_session.chmod(0o755)
    one_line(code, out, err, "Permission denied")
    assert _snapshot(toy_session) == before


def test_help_says_what_the_commands_do(cli):
    code, out, _ = cli("trace", "--help")
    assert code == 0 and "created if new" not in out and "--create" in out
    assert "--quiet" in out and "<bool>" not in out and "BOOLEAN" not in out
    code, out, _ = cli("plant", "check", "--help")
    assert code == 0 and "session" not in out
    code, out, _ = cli("transfer", "--help")
    assert code == 0 and "--backend" in out and "--force" in out
    code, out, err = cli()
    assert code == 0 and "Usage: selfid" in out and "explore" in out and not err.strip()


def test_the_help_is_whole_and_true(cli, toy_session, toy_plain, line_file):
    import typer

    from selfid_cli.cli.main import app
    code, out, _ = cli("--help")
    flat = " ".join(out.split())
    for name, command in typer.main.get_command(app).commands.items():
        short = " ".join((command.short_help or command.help or "").split())
        assert short.endswith(".") and f"{name} {short}" in flat, (name, short)  # whole, not cut at "(Alg."
    assert "session" in out
    code, out, _ = cli("trace", "--help")
    assert code == 0 and "points10" in out and "--apart" in out
    code, out, err = cli("trace", line_file, "--session", toy_session, "--config", toy_plain, "--controller",
                         "broyden", "-q")
    assert "broyden steps" in out and "MPC steps" not in out, out + err
