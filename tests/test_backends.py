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
