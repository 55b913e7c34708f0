"""`selfid export`: a ROS 2 bag that rosbags reads back equal to the log, the dataset and the steps
as npz and csv equal to the session's and the log's, and nothing overwritten."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from selfid_cli.logs.export import ROS_TOPICS, SAME_AS
from selfid_cli.logs.reader import scan_log
from selfid_cli.runs import plan as core_app
from selfid_cli.store.session import Session

LINE = "keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n"


@pytest.fixture
def session(toy, tmp_path):
    traj = tmp_path / "line.yaml"
    traj.write_text(LINE)
    out = core_app.trace(str(traj), str(tmp_path / "s"), backend="toy", initial=8, seed=5, create=True)
    assert out.status == "finished"
    return tmp_path / "s", out.log


def _read_bag(path):
    """{topic: [(ROS type, log time, message)]} as rosbags' own reader and type store read them."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_HUMBLE)
    got: dict[str, list] = {}
    with Reader(path) as bag:
        assert bag.connections and all(c.msgtype == ROS_TOPICS[c.topic][0] for c in bag.connections)
        for conn, ns, raw in bag.messages():
            got.setdefault(conn.topic, []).append((conn.msgtype, ns, ts.deserialize_cdr(raw, conn.msgtype)))
    return got


def _stamp(msg_stamp):
    return msg_stamp.sec * 1_000_000_000 + msg_stamp.nanosec


def _xyz(p):
    return [p.x, p.y, p.z]


def test_rosbags_reads_an_exported_bag_every_topic_count_and_value_equal_to_the_log(session, tmp_path, cli):
    pytest.importorskip("rosbags")
    folder, log = session
    code, out, err = cli("export", folder, "--to", "ros2", "--out", tmp_path / "bags")
    assert code == 0 and err == ""
    bag = tmp_path / "bags" / f"s-{Path(log).stem}"
    assert out.strip() == str(bag) and (bag / "metadata.yaml").is_file()
    assert "storage_identifier: mcap" in (bag / "metadata.yaml").read_text() and list(bag.glob("*.mcap"))

    got = _read_bag(bag)
    msgs = scan_log(log).messages
    by_log: dict[str, list] = {}
    for topic, ns, m in msgs:
        by_log.setdefault(topic, []).append((ns, m))
    # every topic of the log is in the bag, as its own topics or (SAME_AS) another's
    expected = {t for t, (_type, src) in ROS_TOPICS.items() if src in by_log}
    assert set(got) == expected
    assert set(by_log) <= {src for _t, src in ROS_TOPICS.values()} | set(SAME_AS)
    for topic, (_type, src) in ROS_TOPICS.items():
        if src in by_log:  # as many messages as the log, at the same log times
            assert [ns for _t, ns, _m in got[topic]] == [ns for ns, _m in by_log[src]], topic
    assert len(by_log["/observation"]) == len(got["/pom"]) == len(got["/pom_true"])

    def pairs(topic):
        return zip(got[topic], by_log[ROS_TOPICS[topic][1]])

    for topic in ("/pom", "/pom_true"):
        for (_t, ns, ros), (lns, m) in pairs(topic):
            assert _stamp(ros.header.stamp) == ns == lns and ros.header.frame_id == "camera"
            assert _xyz(ros.point) == [m["pose"]["position"][k] for k in "xyz"]
    obs = [m for _ns, m in by_log["/observation"]]
    # the log's /pom is its /observation in m (the writer's own conversion): to within rounding
    assert np.allclose([_xyz(r.point) for _t, _ns, r in got["/pom"]], [[v / 1000 for v in o["z_mm"]] for o in obs],
                       rtol=1e-15, atol=0)
    for (_t, _ns, ros), (_lns, m) in pairs("/control"):
        assert list(ros.position) == m["applied"] and ros.name == [f"u_{i}" for i in range(len(m["applied"]))]
    for (_t, _ns, ros), (_lns, m) in pairs("/control/targets"):
        assert list(ros.position) == m["targets"]
    for (_t, _ns, ros), (_lns, m) in pairs("/reference"):
        assert _xyz(ros.point) == [v / 1000 for v in m["waypoint_mm"]] + [0.0] * (3 - len(m["waypoint_mm"]))
    for (_t, _ns, ros), (_lns, m) in pairs("/reference/keypoint"):
        assert _xyz(ros.point) == [v / 1000 for v in m["keypoint_mm"]] + [0.0] * (3 - len(m["keypoint_mm"]))
    for (_t, _ns, ros), (_lns, m) in pairs("/reference/error"):
        assert ros.data == m["error_mm"] / 1000
    for topic in ("/trajectory", "/mpc/best"):
        for (_t, _ns, ros), (_lns, m) in pairs(topic):
            assert [_xyz(p.pose.position) for p in ros.poses] == [[q["position"][k] for k in "xyz"] for q in m["poses"]]
    for topic in ("/run", "/event", "/summary"):
        for (_t, _ns, ros), (_lns, m) in pairs(topic):
            assert json.loads(ros.data) == m
    levels = {2: 20, 3: 30, 4: 40}
    for (_t, ns, ros), (_lns, m) in pairs("/rosout"):
        assert ros.msg == m["message"] and ros.level == levels[m["level"]] and _stamp(ros.stamp) == ns


def _csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def test_npz_and_csv_carry_the_dataset_and_the_steps(session, tmp_path, cli):
    folder, log = session
    for fmt in ("npz", "csv"):
        code, out, err = cli("export", log, "--to", fmt, "--out", tmp_path / fmt)
        assert code == 0 and err == "" and len(out.splitlines()) == 2
    d = Session.open(folder).load_dataset()
    npz = np.load(tmp_path / "npz" / "s-dataset.npz")
    assert np.array_equal(npz["U"], d.U) and np.array_equal(npz["dZ"], d.dZ) and list(npz["phase"]) == d.phase
    rows = _csv(tmp_path / "csv" / "s-dataset.csv")
    assert len(rows) == len(d.U) and [r["phase"] for r in rows] == d.phase
    assert np.array_equal([[float(r["U_0"]), float(r["U_1"])] for r in rows], d.U)  # repr: exact round trip
    assert np.array_equal([[float(r[f"dZ_{j}"]) for j in range(3)] for r in rows], d.dZ)

    log_msgs = scan_log(log).by_topic()
    controls = log_msgs["control"]
    after = {m["t"]: m for m in log_msgs["observation"]}
    errors = {m["t"]: m["error_mm"] for m in log_msgs["reference"]}
    stem = Path(log).stem
    steps = np.load(tmp_path / "npz" / f"s-{stem}-steps.npz")
    assert list(steps["t"]) == [c["t"] for c in controls] and list(steps["phase"]) == [c["phase"] for c in controls]
    assert np.array_equal(steps["applied"], [c["applied"] for c in controls])
    assert np.array_equal(steps["u"], [c["u"] for c in controls])
    assert np.array_equal(steps["z_mm"], [after[c["t"] + 1]["z_mm"] for c in controls])
    assert np.array_equal(steps["z_true_mm"], [after[c["t"] + 1]["z_true_mm"] for c in controls])
    # a step's error is the /reference logged after it, with the action count after it
    mpc = [i for i, c in enumerate(controls) if c["phase"] == "mpc"]
    assert mpc and all(steps["error_mm"][i] == errors[controls[i]["t"] + 1] for i in mpc)
    assert np.isnan(np.delete(steps["error_mm"], mpc)).all()
    rows = _csv(tmp_path / "csv" / f"s-{stem}-steps.csv")
    assert [int(r["t"]) for r in rows] == list(steps["t"])
    assert np.array_equal([[float(r["applied_0"]), float(r["applied_1"])] for r in rows], steps["applied"])
    assert [r["error_mm"] == "" for r in rows] == list(np.isnan(steps["error_mm"]))


def test_export_overwrites_nothing_and_bad_input_is_one_line(session, tmp_path, cli):
    folder, log = session
    assert cli("export", folder, "--to", "csv", "--out", tmp_path / "x")[0] == 0
    before = {p: p.read_bytes() for p in (tmp_path / "x").iterdir()}
    code, out, err = cli("export", folder, "--to", "csv", "--out", tmp_path / "x")
    assert code == 2 and out == "" and err.count("\n") == 1 and "exists already" in err
    assert {p: p.read_bytes() for p in (tmp_path / "x").iterdir()} == before
    code, out, err = cli("export", folder, "--to", "hdf5", "--out", tmp_path / "y")
    assert code == 2 and err == "selfid: error: --to must be one of ros2, npz, csv, got 'hdf5'\n"
    code, out, err = cli("export", tmp_path / "nothing", "--to", "npz", "--out", tmp_path / "y")
    assert code == 2 and err.count("\n") == 1 and "no such file or folder" in err
    assert not (tmp_path / "y").exists()


def test_ros2_without_rosbags_is_one_line(session, tmp_path, cli, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "rosbags.typesys", None)  # as if not installed: import fails
    code, out, err = cli("export", session[0], "--to", "ros2", "--out", tmp_path / "b")
    assert code == 2 and out == ""
    assert err == "selfid: error: --to ros2 needs the rosbags package: pip install 'selfid[ros]'\n"
    assert not (tmp_path / "b").exists()
