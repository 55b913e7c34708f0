"""`selfid sweep` (parallel, resumable) and `selfid report` (figures and tables from logs only)."""

import json
import shutil
from pathlib import Path

import pytest

from selfid_cli.cli import main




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
    code, text, err = cli("report", str(d / "out"), str(tmp_path / "crashed"), "--out", str(out))
    assert code == 0, err
    for name in ("overlays_default", "overlays_default_transfer", "initial_actions", "sigma", "transfer_default"):
        for ext in ("png", "pdf"):
            assert (out / f"{name}.{ext}").stat().st_size > 1000, name
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 1 + len(logs) + 1
    assert any(",incomplete," in r or ",False," in r for r in rows[1:])  # the cut log is there, marked
    table = (out / "summary.md").read_text()
    assert "| default | trace | 6 |" in table and "| default | transfer | 0 |" in table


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
