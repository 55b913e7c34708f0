"""`selfid report` on what a user's folders really hold: good logs beside garbage, a log damaged in
the middle, a killed run's log, the same folder twice, two experiments; and the metrics beside
Eq. 7's (every step, the max over every trace, completion on the true POM)."""

import os
from pathlib import Path

import numpy as np
import pytest

from selfid_cli.cli.main import main
from selfid_cli.report import load_runs, summary_rows
from selfid_cli.report.tables import summary_markdown

TOY = ("backend: toy\ntoy: {noise_mm: 0.15}\n"
       "algorithm: {model: {restarts: 0}, loop: {gamma: 0.25, b: 1, max_steps_per_keypoint: 12}}\n")


def _sweep(d: Path, name: str) -> Path:
    (d / "toy.yaml").write_text(TOY)
    (d / "line.yaml").write_text("keypoints:\n  - [2.0, 0.0]\n  - [2.0, 2.0]\n")
    exp = d / f"{name}.yaml"
    exp.write_text(f"name: {name}\nout: {d / name}\nn_jobs: 1\nconfig: {d / 'toy.yaml'}\n"
                   f"grid:\n  trajectory: [{d / 'line.yaml'}]\n  initial: [6]\n  sigma: [0.05, 0.1]\n  repeats: 1\n")
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(exp), "-q"])
    assert exc.value.code == 0
    return d / name


@pytest.fixture(scope="module")
def two_sweeps(tmp_path_factory):
    import toybackend

    from selfid_cli.plants import registry
    registry.register(toybackend.TOY)
    d = tmp_path_factory.mktemp("sweeps")
    try:
        yield _sweep(d, "one"), _sweep(d, "two")
    finally:
        registry.unregister("toy")


def _lines(err):
    return [x for x in err.splitlines() if x.strip()]


def test_bad_logs_are_named_and_refused_unless_skipped(two_sweeps, tmp_path, cli):
    one, _ = two_sweeps
    logs = sorted(one.rglob("*.mcap"))
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "garbage.mcap").write_bytes(b"this is not a log\n" * 50)
    (junk / "empty.mcap").write_bytes(b"")
    data = bytearray(logs[0].read_bytes())
    data[len(data) // 2: len(data) // 2 + 64] = b"\xff" * 64
    (junk / "damaged.mcap").write_bytes(bytes(data))
    killed = logs[1].read_bytes()
    (junk / "killed.mcap").write_bytes(killed[: len(killed) * 3 // 5])  # cut short, as SIGKILL leaves it
    out = tmp_path / "rep"
    rel = os.path.relpath(one)
    args = ["report", str(one), rel, str(junk), "--out", str(out)]
    code, text, err = cli(*args)
    lines = _lines(err)
    assert code == 2 and not out.exists(), err
    assert any("garbage.mcap: not an MCAP file" in x for x in lines)
    assert any("empty.mcap: empty file" in x for x in lines)
    assert any("damaged.mcap: corrupt at byte" in x for x in lines)
    assert not any("killed.mcap" in x for x in lines)  # cut short is not bad: reported, marked incomplete
    assert lines[-1].startswith("selfid: error: 3 log(s) cannot be read") and "Traceback" not in err
    code, text, err = cli(*args, "--skip-bad")
    assert code == 0, err
    assert sum("skipped" in x for x in _lines(err)) == 3
    assert any("killed.mcap: the same run as" in x or "the same run as" in x and "killed.mcap" in x for x in _lines(err))
    rows = (out / "runs.csv").read_text().splitlines()[1:]
    assert len(rows) == len(logs)  # the folder given twice and the copy of one run: each run once


def test_two_experiments_are_not_pooled_unless_asked(two_sweeps, tmp_path, cli):
    one, two = two_sweeps
    code, _, err = cli("report", str(one), str(two), "--out", str(tmp_path / "r"))
    assert code == 2 and "2 experiments: one (2 runs), two (2 runs)" in err and not (tmp_path / "r").exists()
    code, _, err = cli("report", str(one), str(two), "--out", str(tmp_path / "r"), "--pool")
    assert code == 0, err
    assert len((tmp_path / "r" / "runs.csv").read_text().splitlines()) == 1 + 4


def test_all_steps_errors_agree_with_eq7_at_mpc_steps_and_add_the_adapting_ones(two_sweeps):
    one, _ = two_sweeps
    runs = load_runs([str(one)])
    assert any(r.adapt_actions for r in runs)  # gamma 0.25 mm on a toy with 0.15 mm of noise: it adapts
    for r in runs:
        s = r.steps
        mpc = np.array([e for e, p in zip(s.errors, s.phases) if p == "mpc"])
        assert np.allclose(mpc, r.errors, rtol=0, atol=1e-12)  # recomputed = logged Eq. 7
        assert len(s.errors) == r.mpc_steps + sum(1 for i, p in enumerate(r.phases) if p == "adapt"
                                                   and i > r.phases.index("mpc"))
        assert s.true_reached is not None and s.true_reached <= r.reached
    adapted = [r for r in runs if r.adapt_actions]
    assert any(r.error_all() != r.error_mean() for r in adapted)
    rows = summary_rows(runs)
    for row in rows:
        cell = [r for r in runs if r.sigma == row["sigma"]]
        assert row["error_max_all_traces_mm"] == max(r.error_all(stat=np.max) for r in cell)
        assert row["finished_true"] == sum(bool(r.finished_true) for r in cell)
    assert "finished (true POM)" in summary_markdown(rows)


def test_a_run_that_did_not_finish_is_not_finished_on_the_true_pom_even_without_steps(two_sweeps):
    # a grasp lost before the first MPC step leaves no step to judge the true POM by: the row
    # still counts it as not finished, instead of making the whole count unknown
    import copy
    import dataclasses

    from selfid_cli.core.records import RunStatus
    from selfid_cli.report.metrics import EMPTY
    one, _ = two_sweeps
    runs = [r for r in load_runs([str(one)]) if r.sigma == 0.1]
    lost = copy.copy(runs[0])
    lost.status = RunStatus.GRASP_LOST
    lost.__dict__["steps"] = EMPTY
    assert lost.finished_true is False
    (row,) = summary_rows([*runs, lost])
    assert row["finished_true"] == sum(bool(r.finished_true) for r in runs)
    unknown = copy.copy(runs[0])
    unknown.__dict__["steps"] = dataclasses.replace(runs[0].steps, true_reached=None)
    assert unknown.finished and unknown.finished_true is None
    (row,) = summary_rows([*runs, unknown])
    assert row["finished_true"] is None  # a finished run the log cannot judge: unknown
