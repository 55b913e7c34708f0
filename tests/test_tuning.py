"""scripts/tune_controllers.py: its grids are valid experiments, tuning and measurement never share
a task, and every controller gets the same number of candidates (one procedure for all)."""

import importlib.util
from pathlib import Path

from selfid_cli.core.controllers import CONTROLLERS
from selfid_cli.experiments.spec import cells, load_experiment

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "tune_controllers.py"


def _script():
    spec = importlib.util.spec_from_file_location("tune_controllers", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_tuning_grids_are_valid_experiments_on_disjoint_tasks(tmp_path):
    t = _script()
    assert set(t.CANDIDATES) == set(CONTROLLERS)
    assert len({len(c) for c in t.CANDIDATES.values()}) == 1  # the same number of candidates each
    assert not set(t.TUNE_OBJECTS) & set(t.MEASURE_OBJECTS)
    assert not set(t.TUNE_TRAJECTORIES) & set(t.MEASURE_TRAJECTORIES) and t.TUNE_SEED != t.MEASURE_SEED
    for limit, anchor in ((None, "trace"), (2.0, "start")):
        base = t.rule(limit, anchor)
        conds = {f"{k}-{i}": t.condition(base, k, c) for k, cs in t.CANDIDATES.items() for i, c in enumerate(cs)}
        path = t.write_experiment(tmp_path, f"tuning-{anchor}", conds, t.TUNE_OBJECTS, t.TUNE_TRAJECTORIES, 12,
                                  t.TUNE_SEED, 2)
        exp, _ = load_experiment(str(path))  # every override checked, every task resolved
        _, todo = cells(exp)
        assert len(todo) == len(conds) * len(t.TUNE_OBJECTS) * len(t.TUNE_TRAJECTORIES)
        assert {c.seed for c in todo} == {t.TUNE_SEED}


def test_a_profile_file_reaches_every_cell_of_the_tuning(tmp_path):
    t = _script()
    realhand = str(Path(__file__).resolve().parent.parent / "configs" / "profiles" / "realhand.yaml")
    base = t.rule(2.0, "trace", realhand)
    assert "sim" not in base  # the profile file's plant settings, not the hardware profile's
    conds = {"mpc-0": t.condition(base, "mpc", t.CANDIDATES["mpc"][0])}
    path = t.write_experiment(tmp_path, "rh", conds, t.TUNE_OBJECTS, t.TUNE_TRAJECTORIES, 12, t.TUNE_SEED, 2, realhand)
    exp, _ = load_experiment(str(path))
    assert exp.config == realhand


def _gen_seeds(name):
    root = Path(__file__).resolve().parent.parent / "configs" / "experiments"
    exp, _ = load_experiment(str(root / f"{name}.yaml"))
    _, todo = cells(exp)
    seeds = set()
    for c in todo:
        for task in (c.object, c.trajectory):
            assert task.startswith("gen:"), task
            seeds.add(int(task.rsplit(":", 1)[1]))
        seeds.add(c.seed)
    return seeds


def test_the_comparisons_never_run_on_a_tuning_seed_and_the_tuning_never_on_theirs():
    for name in ("peers_gen", "peers_gen_budget", "peers_gen_realhand", "peers_gen_budget_realhand",
                 "adaptation_onoff", "adaptation_onoff_realhand"):
        assert max(_gen_seeds(name)) < 1000, name
    for name in ("worst_step_tuning", "worst_step_tuning_realhand"):
        assert min(_gen_seeds(name)) >= 1000, name
