"""logs/reader.py's ``steps``: the one pairing of each /control with the observations around it,
which the report, the hand statistics and the export all read (the same steps in all three, a
torn log's last action left out where an observation after it is needed)."""

import shutil

import numpy as np
import pytest

from selfid_cli.calibrate.readers import read_log
from selfid_cli.logs.export import step_arrays
from selfid_cli.logs.reader import scan_log, steps
from selfid_cli.logs.writer import McapLog
from selfid_cli.report.runs import load_run
from selfid_cli.runs import plan as core_app


@pytest.fixture
def log(toy, tmp_path):
    traj = tmp_path / "line.yaml"
    traj.write_text("keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n")
    out = core_app.trace(str(traj), str(tmp_path / "s"), backend="toy", initial=8, seed=5, create=True)
    assert out.status == "finished"
    return out.log


def _torn(log, path, controls):
    """The log written again up to its ``controls``-th control, flushed and copied before the
    writer finishes: a killed run's log ending between an action and its observation."""
    messages = scan_log(log).messages
    at = [i for i, (topic, _ns, _m) in enumerate(messages) if topic == "/control"][controls - 1]
    w = McapLog(path.with_suffix(".tmp"))
    for topic, ns, msg in messages[:at + 1]:
        w.write(topic, msg, ns)
    w.flush()
    shutil.copy(path.with_suffix(".tmp"), path)
    w.close()
    return path


def _z(obs):
    return [float(x) for x in obs["z_mm"][:2]]


def test_every_action_lies_between_the_observations_before_and_after_it(log):
    scan = scan_log(log)
    data = scan.by_topic()
    st = steps(scan)
    assert st.start == data["observation"][0] and len(st.all) == len(data["control"]) > 10
    assert [s.control for s in st.all] == data["control"]
    assert all(s.after["t"] == s.control["t"] + 1 == s.before["t"] + 1 for s in st.all)  # the writer's t agree
    assert [s.after for s in st.all[:-1]] == [s.before for s in st.all[1:]]
    assert len(st.whole) == len(st.all)


def test_report_hand_statistics_and_export_read_the_same_steps(log):
    scan = scan_log(log)
    whole = steps(scan).whole
    run, series, rows = load_run(log, scan), read_log(log).series, step_arrays(scan)
    assert run.phases == [s.control["phase"] for s in whole] == list(series.phase) == list(rows["phase"])
    assert np.array_equal(run.U, rows["u"]) and np.array_equal(series.u, rows["applied"])
    assert np.array_equal(run.z[1:], rows["z_mm"][:, :2]) and np.array_equal(run.z[1:], series.z1)
    assert np.array_equal(run.z[:-1], series.z0)


def test_a_log_torn_between_an_action_and_its_observation(log, tmp_path):
    torn = _torn(log, tmp_path / "torn.mcap", controls=12)
    scan = scan_log(torn)
    assert not scan.finished and scan.messages[-1][0] == "/control"
    st = steps(scan)
    assert len(st.all) == 12 and st.all[-1].after is None and len(st.whole) == 11
    whole = steps(scan_log(log)).whole[:11]  # the same first 11 steps as the whole log's
    assert [s.control for s in st.whole] == [s.control for s in whole]
    run, series, rows = load_run(torn, scan), read_log(torn).series, step_arrays(scan)
    assert len(run.phases) == len(run.U) == 11 and len(run.z) == 12
    assert np.array_equal(series.z1, [_z(s.after) for s in whole]) and len(series.u) == 11
    assert len(rows["t"]) == 12 and np.isnan(rows["z_mm"][-1]).all() and not np.isnan(rows["z_mm"][:-1]).any()
