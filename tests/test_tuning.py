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
