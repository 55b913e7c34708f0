"""Sweep axes are configuration paths, applied through one overlay (experiments/axes.py): what a
cell's variant or condition sets is what runs, a path set twice is an error naming both, and a
new setting is a sweep axis with no code."""

import pytest

from selfid_cli.errors import ConfigError
from selfid_cli.experiments.spec import cells, load_experiment
from selfid_cli.experiments.sweep import _plan


def _exp(tmp_path, body: str):
    f = tmp_path / "exp.yaml"
    f.write_text(f"name: t\nout: {tmp_path / 'out'}\n" + body)
    return load_experiment(str(f))[0]


def test_a_variants_sigma_is_what_runs(tmp_path):
    exp = _exp(tmp_path, "variants:\n  slow: {base: default, algorithm: {mpc: {sigma: 0.05}}}\n"
                         "grid:\n  variant: [slow, default]\n  initial: [6]\n")
    _, todo = cells(exp)
    by = {c.variant: c for c in todo}
    slow, default = _plan(by["slow"], exp), _plan(by["default"], exp)
    assert slow.cfg.algorithm.mpc.sigma == 0.05 and slow.info.sigma == 0.05
    assert default.cfg.algorithm.mpc.sigma == 0.1
    assert "-s0p05-" in by["slow"].name and "-s0p1-" in by["default"].name


def test_an_axis_set_by_a_variant_too_is_an_error_naming_both(tmp_path):
    with pytest.raises(ConfigError) as e:
        _exp(tmp_path, "variants:\n  slow: {base: default, algorithm: {mpc: {sigma: 0.05}}}\n"
                       "grid:\n  variant: [slow]\n  sigma: [0.1, 0.2]\n")
    msg = str(e.value)
    assert "grid.axes.algorithm.mpc.sigma" in msg and "variants.slow.algorithm.mpc.sigma" in msg, msg
    assert "exp.yaml:" in msg


def test_an_axis_set_by_a_condition_too_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="conditions.hw.sim.profile sets it too"):
        _exp(tmp_path, "conditions:\n  hw: {sim: {profile: hardware}}\n"
                       "grid:\n  condition: [hw]\n  axes:\n    sim.profile: [ideal, hardware]\n")


def test_a_condition_and_a_variant_setting_the_same_path_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="which variant 'v' sets too"):
        _exp(tmp_path, "variants:\n  v: {base: default, algorithm: {learning: {window: 10}}}\n"
                       "conditions:\n  c: {algorithm: {learning: {window: 20}}}\n"
                       "grid:\n  variant: [v]\n  condition: [c]\n")


def test_a_new_setting_is_an_axis_with_no_code(tmp_path):
    exp = _exp(tmp_path, "grid:\n  initial: [6]\n  axes:\n    algorithm.learning.window: [20, 50]\n"
                         "    sim.profile: [ideal, hardware]\n")
    _, todo = cells(exp)
    assert len(todo) == 4
    seen = set()
    for c in todo:
        plan = _plan(c, exp)
        window, profile = plan.cfg.algorithm.learning.window, plan.cfg.plant.profile
        assert dict(c.axes) == {"algorithm.learning.window": window, "sim.profile": profile}
        assert plan.info.axes == dict(c.axes)  # recorded in the run's /run record
        assert f"-window{window}-profile{profile}-" in c.name
        seen.add((window, profile))
    assert seen == {(20, "ideal"), (20, "hardware"), (50, "ideal"), (50, "hardware")}


@pytest.mark.parametrize("axes, needle", [
    ("    algorithm.learning.window: [-5]\n", "algorithm.learning.window: -5:"),
    ("    algorithm.nope.x: [1]\n", "nope"),
    ("    window: [1]\n", "a dotted configuration path"),
    ("    algorithm.learning.window: []\n", "at least one value"),
    ("    algorithm.learning.window: [20, 20]\n", "twice"),
])
def test_a_bad_axis_is_one_line_naming_it(tmp_path, axes, needle):
    with pytest.raises(ConfigError) as e:
        _exp(tmp_path, "grid:\n  axes:\n" + axes)
    assert needle in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_the_mode_axis(tmp_path):
    exp = _exp(tmp_path, "grid:\n  initial: [6]\n  trajectory: [points10]\n  mode: [waypoints, path]\n")
    _, todo = cells(exp)
    plans = {c.mode: _plan(c, exp) for c in todo}
    assert plans["waypoints"].trajectory.mode == "waypoints" and plans["path"].trajectory.mode == "path"
    assert {c.name.split("-")[-2] for c in todo} == {"waypoints", "path"}


def test_a_list_of_grids_runs_each_product_apart(tmp_path):
    exp = _exp(tmp_path, "conditions:\n  offline: {algorithm: {learning: {online: false}}}\n"
                         "grid:\n  - initial: [6]\n    axes:\n      algorithm.controller.kind: [mpc, jacobian]\n"
                         "  - initial: [6]\n    condition: [offline]\n")
    _, todo = cells(exp)
    kinds = sorted((_plan(c, exp).cfg.algorithm.controller.kind, c.condition) for c in todo)
    assert kinds == [("jacobian", ""), ("mpc", ""), ("mpc", "offline")]


def test_overlapping_grids_are_an_error(tmp_path):
    with pytest.raises(ConfigError, match="two cells are both named"):
        _exp(tmp_path, "grid:\n  - initial: [6]\n  - initial: [6, 8]\n")
