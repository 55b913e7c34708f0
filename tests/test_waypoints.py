"""Stop on a point: the waypoints mode of a trace, the competition's task files, the report."""

import dataclasses

import numpy as np
import pytest
from fakes import LinearPlant

from selfid_cli.config.run import VARIANTS
from selfid_cli.config.trajectory_file import load_trajectory
from selfid_cli.core.loop import Runner
from selfid_cli.core.records import EventRecord, ReferenceRecord
from selfid_cli.core.trajectory import Trajectory, point_error
from selfid_cli.errors import ConfigError, UserError
from selfid_cli.logs.writer import read_log

POINTS = Trajectory("pts", np.array([[2.0, 0.0], [2.0, 2.0], [-1.0, 1.5], [0.0, 0.0]]), mode="waypoints")
BOX = (14.4, 12.8)


def _run(plant, params=VARIANTS["default"], traj=POINTS, initial=12):
    recs = []
    r = Runner(plant, params, np.random.default_rng(0), recs.append)
    r.explore(initial)
    r.trace(traj)
    return r, recs


def _with(**kw):
    p = VARIANTS["default"]
    return dataclasses.replace(p, waypoints=dataclasses.replace(p.waypoints, **kw))


def test_each_waypoint_is_held_within_the_tolerance_for_hold_steps_then_recorded():
    params = _with(tolerance_mm=0.3, hold_steps=4)
    r, recs = _run(LinearPlant(noise=0.02), params)
    st = r.state
    assert st.status == "finished" and st.keypoints_total == 4
    assert [w.index for w in st.waypoints] == [1, 2, 3, 4] and all(w.settled for w in st.waypoints)
    z0 = st.z_start[:2]
    for w, x in zip(st.waypoints, POINTS.keypoints):
        assert np.allclose(w.target, x + z0)
        assert w.error <= 0.3
        # the last hold_steps MPC steps on this waypoint ended within the tolerance, the one
        # before them (if any) did not: it stopped as soon as the hold was complete
        refs = [x for x in recs if isinstance(x, ReferenceRecord) and x.keypoint_index == w.index]
        assert len(refs) == w.steps >= 4
    events = [x for x in recs if isinstance(x, EventRecord) and x.kind == "waypoint_recorded"]
    assert [e.data["error"] for e in events] == [w.error for w in st.waypoints]
    s = st.summary()
    assert s["mode"] == "waypoints" and s["waypoints_settled"] == 4
    assert s["waypoint_error_max_mm"] == max(w.error for w in st.waypoints)
    assert s["waypoint_steps_mean"] == np.mean([w.steps for w in st.waypoints])


def test_hold_counts_consecutive_steps_only():
    # every step's observation is checked: the settle decision follows the recorded z exactly
    params = _with(tolerance_mm=0.25, hold_steps=3)
    obs = []
    r = Runner(LinearPlant(noise=0.05, seed=3), params, np.random.default_rng(1),
               lambda rec: obs.append(rec) if type(rec).__name__ in ("ObservationRecord", "ReferenceRecord") else None)
    r.explore(12)
    r.trace(POINTS)
    X = POINTS.keypoints + r.state.z_start[:2]
    for w in r.state.waypoints:
        zs = [o.z for i, o in enumerate(obs) if type(o).__name__ == "ObservationRecord"
              and i + 1 < len(obs) and isinstance(obs[i + 1], ReferenceRecord) and obs[i + 1].keypoint_index == w.index]
        inside = [point_error(z, X[w.index - 1]) <= 0.25 for z in zs]
        assert inside[-3:] == [True] * 3
        assert not any(all(inside[k:k + 3]) for k in range(len(inside) - 3)), "held earlier but did not stop"


def test_a_waypoint_out_of_reach_spends_its_budget_and_the_trace_goes_on():
    params = _with(max_steps=7)
    r, _ = _run(LinearPlant(A=np.zeros((2, 2)) + 1e-9, noise=0.02), params, initial=6)
    st = r.state
    assert st.status == "finished"  # every waypoint recorded
    # the last one is the start, where the POM stayed: it settles in hold_steps
    assert [w.steps for w in st.waypoints] == [7, 7, 7, params.waypoints.hold_steps]
    assert [w.settled for w in st.waypoints] == [False, False, False, True]
    assert st.keypoints_reached == 1
    assert st.waypoints[0].error == pytest.approx(2.0, abs=0.2)


def test_path_mode_is_unchanged_by_the_waypoint_parameters():
    traj = dataclasses.replace(POINTS, mode="path")
    a, ra = _run(LinearPlant(noise=0.02), VARIANTS["default"], traj)
    b, rb = _run(LinearPlant(noise=0.02), _with(tolerance_mm=0.1, hold_steps=9, max_steps=2), traj)
    assert a.state.errors == b.state.errors and a.state.waypoints == [] == b.state.waypoints
    assert a.state.summary()["waypoints"] is None


def _write(tmp_path, text, name="task.yaml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_a_competition_task_file_is_read_in_metres_relative_and_in_waypoints_mode(tmp_path):
    f = _write(tmp_path, "waypoints:\n  - [0.002, 0.0, 0.0]\n  - [-0.001, 0.0035, 0]\n")
    t = load_trajectory(f, box=BOX)
    assert t.mode == "waypoints" and t.relative and t.name == "task"
    assert np.allclose(t.keypoints, [[2.0, 0.0], [-1.0, 3.5]])
    assert np.allclose(load_trajectory(f, scale=0.5).keypoints, [[1.0, 0.0], [-0.5, 1.75]])
    assert load_trajectory(f, mode="path").mode == "path"


def test_the_shipped_task_file_is_refused_unscaled_and_read_scaled():
    with pytest.raises(ConfigError) as exc:
        load_trajectory("trajectories/tasks/rgmc_example.yaml", box=BOX)
    msg = str(exc.value)
    assert msg.startswith("trajectories/tasks/rgmc_example.yaml:") and "waypoints[0]" in msg
    assert "outside the reachable box 14.4 x 12.8 mm" in msg and "\n" not in msg
    t = load_trajectory("trajectories/tasks/rgmc_example.yaml", scale=0.2, box=BOX)
    assert np.abs(t.keypoints).max(axis=0).tolist() == [5.0, 5.0]


def test_waypoints_outside_the_box_are_refused_with_their_line(tmp_path):
    f = _write(tmp_path, "waypoints:\n  - [0.001, 0.0, 0.0]\n  - [0.0, 0.007, 0.0]\n")
    with pytest.raises(ConfigError) as exc:
        load_trajectory(f, box=BOX)
    assert str(exc.value).startswith(f"{f}:3: waypoints[1]: (0.00, 7.00) mm from the start is outside")
    with pytest.raises(ConfigError, match=r"after --scale 3"):
        load_trajectory(f, scale=3.0, box=(100.0, 10.0))
    load_trajectory(f, box=(4.0, 14.2))  # inside a larger box
    # keypoint files are checked in waypoints mode only
    k = _write(tmp_path, "keypoints:\n  - [0.0, 9.0]\n", "far.yaml")
    load_trajectory(k, box=BOX)
    with pytest.raises(ConfigError, match=r"far.yaml:2: keypoints\[0\]"):
        load_trajectory(k, mode="waypoints", box=BOX)


@pytest.mark.parametrize("text, where", [
    ("waypoints:\n  - [0.001, 0.0, 0.002]\n", "waypoints[0]: z = 0.002 m"),
    ("waypoints:\n  - [0.001, 0.0]\n", "waypoints[0]: expected [x, y, z] in metres"),
    ("waypoints: []\n", "waypoints: expected a non-empty list"),
    ("waypoints:\n  - [0.001, 0, 0]\nframe: absolute\n", "frame: unknown field in a task file"),
    ("mode: hold\nkeypoints:\n  - [1, 0]\n", "mode: expected 'path' or 'waypoints'"),
])
def test_bad_task_files_are_one_line_naming_the_field(tmp_path, text, where):
    with pytest.raises(ConfigError) as exc:
        load_trajectory(_write(tmp_path, text), box=BOX)
    assert where in str(exc.value) and "\n" not in str(exc.value)


def test_bad_scale_and_mode_are_user_errors(tmp_path):
    f = _write(tmp_path, "keypoints:\n  - [1, 0]\n")
    for scale in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(UserError, match="--scale must be a finite number > 0"):
            load_trajectory(f, scale=scale)
    with pytest.raises(UserError, match="--mode must be 'path' or 'waypoints'"):
        load_trajectory(f, mode="hold")


def test_cli_waypoints_trace_logs_scale_and_results_and_report_scores_them(toy, tmp_path, cli):
    s = tmp_path / "s"
    task = _write(tmp_path, "name: t\nwaypoints:\n  - [0.01, 0.0, 0.0]\n  - [0.0, 0.01, 0.0]\n  - [0, 0, 0]\n")
    code, out, err = cli("trace", task, "--session", s, "--backend", "toy", "--create", "--initial", "8",
                         "--scale", "0.2", "-q")
    assert code == 0, err
    assert "waypoints 3/3 settled" in out and "scale 0.2" in out
    log = read_log(s / "runs" / "001-trace.mcap")
    info = log["run"][0]["info"]
    assert info["mode"] == "waypoints" and info["scale"] == 0.2
    recorded = [e for e in log["event"] if e["kind"] == "waypoint_recorded"]
    assert [e["data"]["index"] for e in recorded] == [1, 2, 3]
    assert log["summary"][0]["waypoints_settled"] == 3
    code, out, err = cli("trace", task, "--session", s, "--mode", "path", "--scale", "0.2", "-q")
    assert code == 0, err
    code, out, err = cli("report", s, "--out", tmp_path / "rep", "--success-mm", "0.5", "--success-mm", "1")
    assert code == 0, err
    md = (tmp_path / "rep" / "waypoints.md").read_text().splitlines()
    assert "success < 0.5 mm" in md[0] and "steps per point" in md[0]
    rows = {line.split(" | ")[1]: line for line in md[2:]}
    assert set(rows) == {"path", "waypoints"} and "3/3" in rows["waypoints"]
    csv_lines = (tmp_path / "rep" / "waypoints.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + 3


def test_cli_refuses_waypoints_outside_the_box_with_one_line_and_writes_nothing(toy, tmp_path, cli):
    s = tmp_path / "s"
    task = _write(tmp_path, "waypoints:\n  - [0.05, 0.0, 0.0]\n")
    code, out, err = cli("trace", task, "--session", s, "--backend", "toy", "--create", "-q")
    assert code == 2 and out == ""
    assert err.strip().startswith(f"selfid: error: {task}:2: waypoints[0]: (50.00, 0.00) mm") and err.count("\n") == 1
    assert not s.exists()
