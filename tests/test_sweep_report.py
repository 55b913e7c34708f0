"""`selfid sweep` (parallel, resumable) and `selfid report` (figures and tables from logs only)."""

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from selfid_cli.cli.main import main
from selfid_cli.core.records import Phase, RunStatus
from selfid_cli.logs.writer import read_log
from selfid_cli.report import load_run, load_runs, summary_rows
from selfid_cli.report.figures.initial_actions import fig_initial
from selfid_cli.report.figures.overlays import fig_overlays
from selfid_cli.report.figures.sigma import fig_sigma
from selfid_cli.report.figures.transfer import fig_transfer
from selfid_cli.report.figures.variants import fig_variants
from selfid_cli.report.tables import run_row


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "short.yaml").write_text("keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n")
    exp = d / "tiny.yaml"
    exp.write_text(f"""name: tiny
out: {d / 'out'}
n_jobs: 2
grid:
  object: [orange_cube]
  trajectory: [{d / 'short.yaml'}]
  initial: [6, 8]
  sigma: [0.05, 0.1]
  repeats: 1
transfer:
  source_object: orange_cube
  source_initial: 6
  objects: [pill_bottle]
  trajectory: [{d / 'short.yaml'}]
  repeats: 1
""")
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(exp), "-q"])
    assert exc.value.code == 0
    return d, exp


def test_sweep_runs_cells_in_parallel_and_resumes(swept, cli):
    d, exp = swept
    out = d / "out"
    cells = sorted((out / "cells").iterdir())
    assert len(cells) == 5 and len(list((out / "sources").iterdir())) == 1
    pids = {json.loads((c / "manifest.json").read_text())["runs"][0]["pid"] for c in cells}
    assert len(pids) >= 2  # cells ran in more than one process
    stamps = {c.name: (c / "manifest.json").stat().st_mtime_ns for c in cells}
    code, text, _ = cli("sweep", str(exp), "-q")
    assert code == 0 and "0 run, 6 already done" in text
    assert stamps == {c.name: (c / "manifest.json").stat().st_mtime_ns for c in cells}
    shutil.rmtree(cells[0])
    code, text, _ = cli("sweep", str(exp), "-q")
    assert "1 run, 5 already done" in text
    summary = json.loads((out / "sweep.json").read_text())
    assert len(summary["results"]) == 6 and summary["seconds"] >= 0


def test_report_makes_every_figure_and_the_tables_from_logs(swept, tmp_path, cli):
    d, _ = swept
    # a log of a crashed run: a finished log cut short, as a killed process leaves it
    logs = sorted((d / "out").rglob("*.mcap"))
    crashed = tmp_path / "crashed" / "runs"
    crashed.mkdir(parents=True)
    data = logs[1].read_bytes()
    (crashed / "001-trace.mcap").write_bytes(data[: len(data) * 2 // 3])
    out = tmp_path / "rep"
    # the cut copy stands for its run (the full log of it is left out: the same run counts once)
    code, text, err = cli("report", *[str(p) for p in logs if p != logs[1]], str(tmp_path / "crashed"),
                          "--out", str(out))
    assert code == 0, err
    for name in ("overlays_default", "overlays_default_transfer", "initial_actions", "sigma", "transfer_default"):
        for ext in ("png", "pdf"):
            assert (out / f"{name}.{ext}").stat().st_size > 1000, name
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 1 + len(logs)
    assert any(",incomplete," in r or ",False," in r for r in rows[1:])  # the cut log is there, marked
    table = (out / "summary.md").read_text()
    assert "| default | trace | 6 |" in table and "| default | transfer | 0 |" in table


def test_fresh_logs_carry_sigma_in_their_run_info(swept):
    d, _ = swept
    for path in sorted((d / "out").rglob("*.mcap")):
        info = read_log(path)["run"][0]["info"]
        assert info["sigma"] is not None and load_run(path).sigma == info["sigma"], path


@pytest.fixture(scope="module")
def varied(swept):
    """The swept runs, and a copy of them as a second variant, with adapting actions added (the
    tiny sweep adapts none) and two traces of the copy, at different levels, not finished, so that
    the figure checks below cannot pass on zeros alone."""
    d, _ = swept
    runs = load_runs([str(d / "out")])

    def adapted(r, n, **kw):  # n adapting actions more, each leaving the POM where it was
        def more(z):
            return None if z is None else np.vstack([z, np.repeat(z[-1:], n, axis=0)])
        return dataclasses.replace(r, phases=r.phases + [Phase.ADAPT] * n, z=more(r.z), z_true=more(r.z_true),
                                   U=np.vstack([r.U, np.zeros((n, r.U.shape[1]))]), **kw)

    out = [adapted(r, i) for i, r in enumerate(runs)]
    out += [adapted(r, 2 * i + 1, variant="paper", status=RunStatus.STEP_BUDGET if i in (1, 2) else r.status)
            for i, r in enumerate(runs)]
    return out


def _pooled(rows, key, weight):
    """The mean over the runs behind several summary rows, from each row's mean and count; None
    when no run counts."""
    rows = [row for row in rows if row[weight]]
    if not rows:
        return None
    return pytest.approx(sum(row[key] * row[weight] for row in rows) / sum(row[weight] for row in rows), rel=1e-12)


def _plotted(v):
    """A plotted value as the table has it: nan (nothing to plot) is None there."""
    return None if np.isnan(v) else v


def _cells(fig, rows, key):
    """(variant's series, point index, the summary rows behind that point) for every point: the
    figure pools the rows of the other setting at each level."""
    for variant, s in fig.series.items():
        for i, level in enumerate(fig.levels):
            yield s, i, [row for row in rows if row["kind"] == "trace" and row["variant"] == variant
                         and row[key] == level]


def test_initial_actions_figure_plots_the_summary_of_each_level(varied, tmp_path):
    fig = fig_initial(varied, tmp_path)
    rows = summary_rows(varied)
    assert fig.levels == [6, 8] and sorted(fig.series) == ["default", "paper"]
    assert any(row["finished"] < row["runs"] for row in rows)
    for s, i, cell in _cells(fig, rows, "initial"):
        assert len(cell) == 2
        assert len(s.errors[i]) == sum(row["finished"] for row in cell)
        assert _plotted(s.error_means[i]) == _pooled(cell, "error_mean_mm", "finished")
        assert len(s.adapt[i]) == sum(row["finished"] for row in cell)  # boxes: finished traces
        assert len(s.adapt_unfinished[i]) == sum(row["runs"] - row["finished"] for row in cell)
        assert _plotted(np.mean(s.adapt[i]) if s.adapt[i] else np.nan) == _pooled(cell, "adapt_mean_finished", "finished")
        assert np.mean(s.adapt[i] + s.adapt_unfinished[i]) == _pooled(cell, "adapt_mean", "runs")
    assert [p.name for p in fig.paths] == ["initial_actions.png", "initial_actions.pdf"]
    assert all(p.stat().st_size > 1000 for p in fig.paths)


def test_sigma_figure_bars_are_the_summary_adapting_means(varied, tmp_path):
    fig = fig_sigma(varied, tmp_path)
    rows = summary_rows(varied)
    assert fig.levels == [0.05, 0.1] and sorted(fig.series) == ["default", "paper"]
    for s, i, cell in _cells(fig, rows, "sigma"):
        assert len(cell) == 2 and cell[0]["adapt_mean"] != cell[1]["adapt_mean"]
        assert _plotted(s.adapt_mean[i]) == _pooled(cell, "adapt_mean_finished", "finished")  # bars: finished
        assert s.finished[i] == sum(row["finished"] for row in cell) and s.runs[i] == sum(row["runs"] for row in cell)
        assert _plotted(s.error_mean[i]) == _pooled(cell, "error_mean_mm", "finished")
        # the error panel's points, n and spread: each finished trace's mean error
        assert len(s.errors[i]) == s.finished[i] and _plotted(np.mean(s.errors[i]) if s.errors[i] else np.nan) \
            == _pooled(cell, "error_mean_mm", "finished")
        assert s.error_sd[i] == (np.std(s.errors[i], ddof=1) if len(s.errors[i]) > 1 else 0.0)
        assert s.share_finished[i] == sum(row["finished"] for row in cell) / sum(row["runs"] for row in cell)
    assert [p.name for p in fig.paths] == ["sigma.png", "sigma.pdf"]


def test_transfer_figure_boxes_hold_the_summarised_runs(varied, tmp_path):
    fig = fig_transfer(varied, tmp_path)
    rows = summary_rows(varied)
    assert [p.variant for p in fig.panels] == ["default", "paper"]
    assert [p.name for p in fig.paths] == [f"transfer_{v}.{e}" for v in ("default", "paper") for e in ("png", "pdf")]
    for p in fig.panels:
        assert p.source_object == "orange_cube" and p.targets == ["pill_bottle"]
        (target,) = [row for row in rows if row["variant"] == p.variant and row["kind"] == "transfer"]
        errors = sum(p.target_errors, [])
        explored = sum(p.target_explored, [])
        assert (p.finished, p.total) == (len(errors), len(explored)) == (target["finished"], target["runs"])
        assert np.mean(errors) == pytest.approx(target["error_mean_mm"], rel=1e-12)
        assert np.mean(explored) == pytest.approx(target["explore_mean"] + target["adapt_mean"], rel=1e-12)
        source = [row for row in rows if row["variant"] == p.variant and row["kind"] == "trace"
                  and row["initial"] == p.source_initial]
        assert len(p.source_errors) == sum(row["finished"] for row in source) > 0
        assert len(p.source_explored) == sum(row["runs"] for row in source)
        assert np.mean(p.source_errors) == _pooled(source, "error_mean_mm", "finished")
        assert np.mean(p.source_explored) == pytest.approx(
            sum((row["explore_mean"] + row["adapt_mean"]) * row["runs"] for row in source) / len(p.source_explored))


def test_overlays_draw_one_run_per_cell_with_the_actions_the_table_counts(swept, tmp_path):
    d, _ = swept
    runs = load_runs([str(d / "out")])
    fig = fig_overlays(runs, tmp_path)
    assert [g.name for g in fig.grids] == ["overlays_default", "overlays_default_transfer"]
    assert [p.name for p in fig.paths] == [f"{g.name}.{e}" for g in fig.grids for e in ("png", "pdf")]
    rows = [run_row(r) for r in runs]
    for grid in fig.grids:
        traced = [row for row in rows if row["keypoints_total"] and row["variant"] == grid.variant
                  and (row["command"] == "transfer") == (grid.kind == "transfer")]
        assert set(grid.cells) == {(row["object"], row["trajectory"]) for row in traced}
        for o in grid.cells.values():
            (row,) = [row for row in rows if row["log"] == str(o.run.path)]
            assert len(o.exploratory) == row["explore_actions"] and len(o.adapting) == row["adapt_actions"]
            assert len(o.reference) == row["keypoints_total"] + 1
            assert o.executed is not None and len(o.executed) == row["mpc_steps"] + row["adapt_actions"] + 1
    # the title says what is drawn: the sweep's 4 traces of a cell differ in initial actions (6, 8),
    # its transfers do not
    trace_grid, transfer_grid = fig.grids
    assert set().union(*trace_grid.initials.values()) == {6, 8}
    assert "one trace per panel of n = 4, the lowest seed (its traces differ in initial actions" in trace_grid.title()
    assert transfer_grid.title().endswith("one trace per panel of n = 1, the lowest seed")


def test_fewer_than_five_values_are_drawn_as_points_not_a_box():
    from selfid_cli.report.style import MIN_BOX, boxes, pyplot
    assert MIN_BOX == 5
    fig, ax = pyplot().subplots()
    boxes(ax, [[1.0, 2.0], [1.0, 2.0, 3.0, 4.0, 5.0], []], [0, 1, 2], "blue")
    circles = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert len(circles) == 1 and list(circles[0].get_ydata()) == [1.0, 2.0]  # the 2: points, at x 0
    assert all(abs(x) < 0.2 for x in circles[0].get_xdata())
    medians = [ln for ln in ax.lines if ln.get_marker() != "o" and len(ln.get_xdata()) == 2
               and ln.get_ydata()[0] == ln.get_ydata()[1] == 3.0]
    assert medians  # the 5: a box, its median at 3
    assert [t.get_text() for t in ax.texts] == ["n=2", "n=5", "n=0"]


@pytest.mark.parametrize("body, needle", [
    ("name: x\nout: o\ngrid:\n  object: [teapot]\n", ":4: grid.object: unknown object 'teapot'"),
    ("name: x\nout: o\ngrid:\n  variant: [fancy]\n", ":4: grid.variant: unknown variant 'fancy'"),
    ("name: x\nout: o\ngrid:\n  repeats: 0\n", ":4: grid.repeats: must be >= 1"),
    ("name: x\nout: o\n", "give a grid, a transfer block, or both"),
    ("name: x\nout: o\ngird: {}\n", ":3: gird: unknown field"),
])
def test_bad_experiment_file_one_line_exit_2(tmp_path, cli, body, needle):
    f = tmp_path / "bad.yaml"
    f.write_text(body)
    code, out, err = cli("sweep", str(f))
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and len(lines) == 1 and needle in lines[0], err
    assert not (Path.cwd() / "o").exists()


def test_report_of_nothing_is_a_clear_error(tmp_path, cli):
    code, _, err = cli("report", str(tmp_path), "--out", str(tmp_path / "r"))
    assert code == 2 and "no MCAP logs" in err


def test_variants_figure_draws_each_labels_finished_errors_and_completion(varied, tmp_path):
    assert fig_variants(varied, tmp_path).paths == []  # two levels of initial actions: Fig. 9's job
    traces = [r for r in varied if r.command == "trace"]
    stopped = next(r for r in traces if not r.finished)  # one level holding a trace that did not finish
    one = [r for r in traces if r.model_initial == stopped.model_initial and r.sigma == stopped.sigma]
    fig = fig_variants(one, tmp_path)
    assert fig.labels == ["default", "paper"] and [p.name for p in fig.paths] == ["variants.png", "variants.pdf"]
    for label, errors, finished, runs in zip(fig.labels, fig.errors, fig.finished, fig.runs):
        mine = [r for r in one if r.variant == label]
        assert runs == len(mine) and finished == sum(r.finished for r in mine)
        assert sorted(errors) == sorted(r.error_mean() for r in mine if r.finished)
    assert fig.finished[1] < fig.runs[1] and len(fig.errors[1]) == fig.finished[1]  # unfinished: not in the box
    # a trace in waypoints mode is counted under a label of its own, never left out
    mixed = [dataclasses.replace(r, mode="waypoints") if i == 0 else r for i, r in enumerate(one)]
    fig = fig_variants(mixed, tmp_path)
    assert f"{mixed[0].variant} (waypoints)" in fig.labels and sum(fig.runs) == len(mixed)
