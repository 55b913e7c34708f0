"""Backends are registered, not branched on: a toy backend added with one registration runs
through the CLI like the shipped ones."""

import ast
from pathlib import Path

from selfid_cli.logs.writer import read_log
from selfid_cli.store.session import Session

ROOT = Path(__file__).resolve().parent.parent


def test_a_toy_backend_explores_and_traces_through_the_cli(toy, tmp_path, cli):
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [2.0, 0.0]\n  - [2.0, 2.0]\n")
    s = tmp_path / "sess"
    code, out, err = cli("explore", "--session", s, "--backend", "toy", "--initial", "10", "-q")
    assert code == 0, out + err
    assert "backend toy" in out and "10 exploratory" in out
    code, out, err = cli("trace", line, "--session", s, "-q")
    assert code == 0, out + err
    assert "keypoints 2/2 reached" in out
    sess = Session.open(s)
    assert sess.setup["backend"] == "toy" and sess.setup["control_dim"] == 2
    assert sess.manifest["config"]["plant"]["noise_mm"] == 0.02  # the toy's own typed settings
    log = read_log(s / sess.manifest["runs"][-1]["log"])
    assert log["run"][0]["info"]["backend"] == "toy"
    assert log["summary"][0]["status"] == "finished"


def test_a_toy_backend_takes_its_settings_from_a_config_section(toy, tmp_path, cli):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("backend: toy\ntoy:\n  noise_mm: 0.0\n")
    s = tmp_path / "sess"
    code, out, err = cli("explore", "--session", s, "--config", cfg, "--initial", "6", "-q")
    assert code == 0, out + err
    data = read_log(s / "runs" / "001-explore.mcap")
    assert all(o["z_mm"] == o["z_true_mm"] for o in data["observation"])  # no noise: the setting took
    cfg.write_text("backend: toy\ntoy:\n  noise_mm: -1\n")
    code, out, err = cli("explore", "--session", tmp_path / "other", "--config", cfg, "--initial", "6")
    assert code == 2 and f"{cfg}:3: toy.noise_mm: must be >= 0" in err


def test_unknown_backend_is_one_line_naming_the_known_ones(tmp_path, cli):
    code, out, err = cli("explore", "--session", tmp_path / "s", "--backend", "nope")
    assert code == 2 and "--backend must be one of" in err and "sim" in err and "hardware" in err
    assert not (tmp_path / "s").exists()


def _names_compared_with(tree: ast.AST, names: set[str]) -> list[int]:
    """Lines where a string constant in ``names`` is compared (==, !=, in) or matched."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for c in [node.left, *node.comparators]:
                consts = c.elts if isinstance(c, (ast.Tuple, ast.List, ast.Set)) else [c]
                if any(isinstance(x, ast.Constant) and x.value in names for x in consts):
                    lines.append(node.lineno)
    return lines


def test_no_module_outside_plants_branches_on_a_backend_name():
    names = {"sim", "hardware"}
    offenders = []
    for path in (ROOT / "selfid_cli").rglob("*.py"):
        if "plants" in path.relative_to(ROOT / "selfid_cli").parts:
            continue
        for line in _names_compared_with(ast.parse(path.read_text()), names):
            offenders.append(f"{path.relative_to(ROOT)}:{line}")
    assert not offenders, offenders


def _installed_toy(tmp_path, value="toybackend:TOY"):
    """A folder that looks to importlib.metadata like an installed package declaring the toy
    backend's entry point (group selfid.backends), with the module beside it."""
    site = tmp_path / "site"
    dist = site / "selfid_toy-1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: selfid-toy\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[selfid.backends]\ntoy = {value}\n")
    (site / "toybackend.py").write_text((ROOT / "tests" / "toybackend.py").read_text())
    return site


def _selfid(site, *args, cwd):
    import os
    import subprocess
    import sys
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, "-m", "selfid_cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_a_backend_of_another_package_is_found_by_its_entry_point_also_in_sweep_workers(tmp_path):
    site = _installed_toy(tmp_path)
    (tmp_path / "line.yaml").write_text("name: line\nunits: mm\nkeypoints:\n  - [1.0, 0.0]\n")
    (tmp_path / "exp.yaml").write_text(f"name: toy\nout: {tmp_path / 'out'}\nn_jobs: 2\nbackend: loky\n"
                                       "config: toy.yaml\ngrid:\n  trajectory: [line.yaml]\n  initial: [6]\n"
                                       "  repeats: 2\n")
    (tmp_path / "toy.yaml").write_text("backend: toy\n")
    res = _selfid(site, "sweep", tmp_path / "exp.yaml", "-q", cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "finished 2" in res.stdout, res.stdout


def test_a_broken_entry_point_is_one_line_naming_its_package(tmp_path):
    site = _installed_toy(tmp_path, "no_such_module:TOY")
    res = _selfid(site, "explore", "--session", tmp_path / "s", "--backend", "toy", cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "the backend 'toy' of selfid-toy (no_such_module:TOY) cannot be loaded" in lines[0], lines
