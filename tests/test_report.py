"""What a run was, read from its /run message: the RunInfo it carries, or, in logs written before
RunInfo held the whole record, the /run fields and the configuration snapshot."""

from pathlib import Path

import numpy as np

from selfid_cli.report.runs import longest_repeat, run_info
from selfid_cli.runs.runinfo import RunInfo

CONFIG = {"algorithm": {"mpc": {"sigma": 0.3}}}


def test_run_info_is_read_from_the_typed_record_not_the_configuration():
    info = RunInfo(command="transfer", variant="paper", seed=4, backend="sim", object="apple", object_spec="apple",
                   initial=0, sigma=0.1, trajectory="pi", source_object="orange_cube")
    msg = {"command": "trace", "variant": "default", "seed": 0, "info": {**info.to_dict(), "config": CONFIG}}
    assert run_info(msg) == info


def test_a_log_from_before_run_info_takes_sigma_from_its_configuration():
    msg = {"command": "trace", "variant": "paper", "seed": 3,
           "info": {"trajectory": "pi", "initial": 20, "object": "apple", "backend": "sim", "config": CONFIG}}
    info = run_info(msg)
    assert (info.command, info.variant, info.seed, info.sigma) == ("trace", "paper", 3, 0.3)
    assert (info.object, info.trajectory, info.initial) == ("apple", "pi", 20)


def test_a_log_without_sigma_anywhere_reports_none():
    info = run_info({"command": "explore", "variant": "default", "seed": 0, "info": {"object": "apple"}})
    assert info.sigma is None and info.command == "explore"


def _disturbed_run(errors, error_t, at, phases, gamma=2.0, variant="default"):
    from selfid_cli.report.runs import Run
    n = len(phases)
    return Run(path=Path("x.mcap"), command="trace", variant=variant, seed=0, object="apple", trajectory="square",
               initial=0, sigma=0.1, source_object=None, status="finished", complete=True, keypoints=None,
               start=None, z=np.zeros((n + 1, 2)), phases=phases, U=np.zeros((n, 2)), errors=np.array(errors),
               error_t=np.array(error_t), errors_true=np.array(errors), reached=1, total=1, gamma=gamma,
               disturbed_at=[at])


def test_recovery_from_a_disturbance_counts_steps_and_adapting_actions(tmp_path):
    from selfid_cli.report.figures.disturbance import fig_disturbance, recovery
    # actions 0-19 explore; MPC steps follow actions 20..; the bump after action 22
    phases = ["explore"] * 20 + ["mpc", "mpc", "mpc", "adapt", "adapt", "mpc", "mpc", "mpc"]
    errs, ts = [0.1, 0.2, 2.5, 1.0, 0.2, 0.1], [21, 22, 23, 26, 27, 28]
    r = _disturbed_run(errs, ts, 22, phases)
    rec = recovery(r)
    assert rec.before_mm == 0.1 and rec.peak_mm == 2.5 and rec.updates_triggered
    assert rec.steps == 3 and rec.adapt == 2  # over gamma at the 2nd step after, back under at the 3rd
    calm = recovery(_disturbed_run([0.1, 0.2, 0.9, 0.3], [21, 22, 23, 24], 22, phases[:24]))
    assert calm.steps == 0 and calm.adapt == 0 and not calm.updates_triggered
    never = recovery(_disturbed_run([0.1, 0.2, 2.5, 3.0], [21, 22, 23, 24], 22, phases[:24]))
    assert never.steps is None
    drawn = fig_disturbance([r, _disturbed_run(errs, ts, 22, phases, variant="paper")], tmp_path)
    assert [row["variant"] for row in drawn.rows] == ["default", "paper"]
    assert drawn.rows[0]["steps_to_recover_median"] == 3.0
    k = list(drawn.steps).index(0)  # step 0: the first MPC step after the event (its error 0.2)
    assert drawn.median["default"][k] == 0.2 and drawn.median["default"][k - 1] == 0.1
    assert (tmp_path / "disturbance.png").exists() and "| default | 1 | 1 | 1 | 1 |" in (tmp_path / "disturbance.md").read_text()


def test_longest_repeat_counts_equal_consecutive_controls_only():
    u, v = [1.0, -0.5], [0.2, 0.3]
    assert longest_repeat(np.zeros((0, 2))) == 0
    assert longest_repeat(np.array([u])) == 1
    assert longest_repeat(np.array([u, v, u, v])) == 1  # alternating: no repeat
    assert longest_repeat(np.array([u, u, v, v, v, u])) == 3
    assert longest_repeat(np.array([u, [1.0 + 1e-6, -0.5]])) == 1  # a different control, however close


def test_errors_by_segment_set_segment_one_apart():
    from selfid_cli.report.metrics import segment_errors
    errors = np.array([3.0, 2.0, 0.2, 0.1, 0.3])
    error_t = np.array([13, 14, 15, 16, 20])          # action counts after each MPC step
    step_keypoint = {12: 1, 13: 1, 14: 2, 15: 2, 19: 3}  # action index -> keypoint tracked
    first, rest = segment_errors(errors, error_t, step_keypoint)
    assert first.tolist() == [3.0, 2.0] and rest.tolist() == [0.2, 0.1, 0.3]


def test_runs_without_a_sigma_are_one_group():
    import dataclasses

    from selfid_cli.report.tables import summary_rows
    phases = ["explore"] * 4 + ["mpc", "mpc"]
    base = _disturbed_run([0.2, 0.1], [5, 6], 5, phases)
    old = [dataclasses.replace(base, path=Path(f"old{i}.mcap"), sigma=None, seed=i) for i in range(2)]  # old logs
    rows = summary_rows([*old, dataclasses.replace(base, path=Path("new.mcap"), sigma=0.1)])
    assert [(r["sigma"], r["runs"]) for r in rows] == [(None, 2), (0.1, 1)]
