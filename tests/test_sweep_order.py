"""A sweep starts its longest cells first (selfid_cli/experiments/spec.py: estimated_seconds,
longest_first), and still reports its cells in the grid's order."""

import json

from selfid_cli.experiments import sweep
from selfid_cli.experiments.spec import Cell, cell_estimates, cells, estimated_seconds, load_experiment, longest_first


def _cell(name, variant="default", trajectory="square", initial=20, kind="trace"):
    return Cell(kind, name, variant, "orange_cube", trajectory, initial, 0.1, 0, 0)


def test_longest_first_sorts_by_the_estimate_and_keeps_ties_in_their_order():
    todo = [_cell(n) for n in "abcde"]
    cost = {"a": 1.0, "b": 3.0, "c": 1.0, "d": 2.0, "e": 1.0}
    assert [c.name for c in longest_first(todo, lambda c: cost[c.name])] == ["b", "d", "a", "c", "e"]
    assert [c.name for c in todo] == list("abcde")  # the input is left as it was
    assert longest_first([], lambda c: 0.0) == []


def test_the_estimate_grows_with_the_path_the_initial_actions_and_the_paper_variant():
    square, spiral = 27.0, 18.4  # mm: the shipped square's and spiral's paths from the start
    t = _cell("t")
    assert estimated_seconds(t, square, False) > estimated_seconds(t, spiral, False)
    assert estimated_seconds(_cell("n30", initial=30), square, False) > estimated_seconds(_cell("n10", initial=10), square, False)
    # the paper variant's shortest cell is estimated longer than the default's longest
    assert estimated_seconds(_cell("p", initial=10), spiral, True) > estimated_seconds(_cell("d", initial=30), square, False)
    # a transfer (no exploration) is shorter than a cell that explores first, a source shorter still
    assert estimated_seconds(_cell("x", initial=0, kind="transfer"), square, False) < estimated_seconds(t, square, False)
    assert estimated_seconds(_cell("s", trajectory=None, kind="source"), 0.0, False) < estimated_seconds(t, square, False)


def _experiment(tmp_path, body=""):
    f = tmp_path / "e.yaml"
    f.write_text(f"""name: e
out: {tmp_path / 'out'}
n_jobs: 1
variants:
  literal: {{base: paper}}
grid:
  variant: [default, literal]
  object: [orange_cube]
  trajectory: [spiral, square]
  initial: [10, 30]
{body}""")
    return load_experiment(str(f))[0]


def test_an_experiments_cells_are_ordered_by_their_variant_trajectory_and_actions(tmp_path):
    exp = _experiment(tmp_path)
    _, todo = cells(exp)
    order = [c.name for c in longest_first(todo, cell_estimates(exp))]
    assert order == ["literal-orange_cube-square-n30-s0p1-r0", "literal-orange_cube-square-n10-s0p1-r0",
                     "literal-orange_cube-spiral-n30-s0p1-r0", "literal-orange_cube-spiral-n10-s0p1-r0",
                     "default-orange_cube-square-n30-s0p1-r0", "default-orange_cube-square-n10-s0p1-r0",
                     "default-orange_cube-spiral-n30-s0p1-r0", "default-orange_cube-spiral-n10-s0p1-r0"]


def test_the_sweep_starts_the_longest_cells_first_and_reports_in_the_grids_order(tmp_path, monkeypatch):
    exp = _experiment(tmp_path)
    _, todo = cells(exp)
    started = []

    def run_cell(cell, exp, parent=None, sweep=""):
        started.append(cell.name)
        return {"cell": cell.info(), "session": "", "status": "finished", "skipped": False, "seconds": 0.0}
    monkeypatch.setattr(sweep, "run_cell", run_cell)
    res = sweep.run_sweep(str(tmp_path / "e.yaml"), jobs=1, progress=False)
    assert started == [c.name for c in longest_first(todo, cell_estimates(exp))] != [c.name for c in todo]
    written = json.loads((tmp_path / "out" / "sweep.json").read_text())["results"]
    assert [r["cell"]["name"] for r in res.results] == [r["cell"]["name"] for r in written] == [c.name for c in todo]


def test_a_sweep_with_its_progress_bar_ends_cleanly(tmp_path, monkeypatch):
    import io

    from selfid_cli.cli.console import console
    _, todo = cells(_experiment(tmp_path))

    def run_cell(cell, exp, parent=None, sweep=""):
        return {"cell": cell.info(), "session": "", "status": "finished", "skipped": False, "seconds": 0.0}
    monkeypatch.setattr(sweep, "run_cell", run_cell)
    text = io.StringIO()
    res = sweep.run_sweep(str(tmp_path / "e.yaml"), jobs=1, console=console(file=text, force_terminal=True),
                          progress=True)  # the command line's console, made at first use: rich's Live enters it
    assert len(res.results) == len(todo) and f"{len(todo)}/{len(todo)}" in text.getvalue()
