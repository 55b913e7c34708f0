"""`selfid export RUNS... --to ros2|npz|csv --out DIR`: a run's log and a session's dataset in the
formats other tools read.

* ``ros2``: one rosbag2 per log (a folder with ``metadata.yaml`` and an MCAP file, storage
  ``mcap``, serialization ``cdr``), written with ``rosbags`` (the optional extra ``ros``), in
  standard ROS 2 (Humble) message types, SI units (REP 103: metres), each message stamped with
  the log time of the message it comes from. ``ROS_TOPICS`` is the mapping; ``ros2 bag info``,
  ``ros2 bag play``, rqt, rviz and Foxglove read it without selfid.
* ``npz`` / ``csv``: per session its dataset D (controls U in action units, POM motions dZ in mm,
  the phase of each point), and per log its steps: one row per executed action (t, phase, the
  requested and applied controls, the actuator targets, clipped, the measured and true POM after
  it in mm, and the MPC step's error, Eq. 7, in mm where there was one).

Inputs are logs, session folders or sweep folders, as for `selfid report`; a log cut short by a
killed run is exported as far as it goes. Nothing is overwritten: a file or bag that exists
already is refused (one line, exit 2) before anything is written.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli.errors import UserError
from selfid_cli.logs.reader import LogScan, Step, scan_log, steps
from selfid_cli.store.session import Session

FORMATS = ("ros2", "npz", "csv")

# bag topic -> (ROS 2 type, the log topic it comes from)
ROS_TOPICS: dict[str, tuple[str, str]] = {
    "/run": ("std_msgs/msg/String", "/run"),                       # the log's JSON message, whole
    "/control": ("sensor_msgs/msg/JointState", "/control"),        # position: the applied controls u_0..
    "/control/targets": ("sensor_msgs/msg/JointState", "/control"),  # position: the actuator targets a_0..
    "/pom": ("geometry_msgs/msg/PointStamped", "/pom"),            # measured POM, m, frame camera
    "/pom_true": ("geometry_msgs/msg/PointStamped", "/pom_true"),  # true POM (simulation), m
    "/reference": ("geometry_msgs/msg/PointStamped", "/reference"),  # the nearest waypoint, m
    "/reference/keypoint": ("geometry_msgs/msg/PointStamped", "/reference"),  # the keypoint aimed at, m
    "/reference/error": ("std_msgs/msg/Float64", "/reference"),    # Eq. 7's error (measured POM), m
    "/trajectory": ("nav_msgs/msg/Path", "/trajectory"),           # the keypoints, m
    "/mpc/best": ("nav_msgs/msg/Path", "/mpc/best"),               # the chosen rollout, m
    "/mpc/rollouts": ("std_msgs/msg/String", "/mpc/rollouts"),     # JSON (only with loop.log_all_rollouts)
    "/event": ("std_msgs/msg/String", "/event"),                   # JSON: t, kind, message, data
    "/rosout": ("rcl_interfaces/msg/Log", "/log"),                 # the events as log lines
    "/summary": ("std_msgs/msg/String", "/summary"),               # JSON: the run's metrics
}
# the log's topics the bag carries under another: /observation is /pom and /pom_true (in m)
SAME_AS = {"/observation": ("/pom", "/pom_true")}
_ROS_LEVEL = {1: 10, 2: 20, 3: 30, 4: 40, 5: 50}  # foxglove.Log level -> rcl_interfaces/Log level
FRAME = "camera"


@dataclasses.dataclass
class Exported:
    written: list[Path]
    notes: list[str]


def _typestore() -> Any:
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise UserError("--to ros2 needs the rosbags package: pip install 'selfid[ros]'") from None
    return get_typestore(Stores.ROS2_HUMBLE)


def _stamp(ts: Any, ns: int) -> Any:
    return ts.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(ts: Any, ns: int) -> Any:
    return ts.types["std_msgs/msg/Header"](stamp=_stamp(ts, ns), frame_id=FRAME)


def _point(ts: Any, ns: int, p_m: list) -> Any:
    p = [float(x) for x in p_m] + [0.0] * (3 - len(p_m))
    return ts.types["geometry_msgs/msg/PointStamped"](
        header=_header(ts, ns), point=ts.types["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]))


def _point_mm(ts: Any, ns: int, p_mm: list) -> Any:
    return _point(ts, ns, [float(x) / 1000.0 for x in p_mm])


def _xyz(pose: dict) -> list:
    return [pose["position"][k] for k in "xyz"]  # the log's foxglove poses are in m already


def _path(ts: Any, ns: int, poses: list[dict]) -> Any:
    T = ts.types
    identity = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    stamped = [T["geometry_msgs/msg/PoseStamped"](header=_header(ts, ns), pose=T["geometry_msgs/msg/Pose"](
        position=_point(ts, ns, _xyz(p)).point, orientation=identity)) for p in poses]
    return T["nav_msgs/msg/Path"](header=_header(ts, ns), poses=stamped)


def _joints(ts: Any, ns: int, prefix: str, values: list) -> Any:
    n = len(values)
    return ts.types["sensor_msgs/msg/JointState"](
        header=_header(ts, ns), name=[f"{prefix}{i}" for i in range(n)], position=np.asarray(values, dtype=np.float64),
        velocity=np.zeros(0), effort=np.zeros(0))


def _string(ts: Any, _ns: int, msg: dict) -> Any:
    return ts.types["std_msgs/msg/String"](data=json.dumps(msg))


def _rosout(ts: Any, ns: int, msg: dict) -> Any:
    return ts.types["rcl_interfaces/msg/Log"](stamp=_stamp(ts, ns), level=_ROS_LEVEL.get(int(msg["level"]), 20),
                                               name=msg.get("name", "selfid"), msg=msg["message"], file="",
                                               function="", line=0)


_CONVERT: dict[str, Callable[[Any, int, dict], Any]] = {
    "/run": _string, "/mpc/rollouts": _string, "/event": _string, "/summary": _string, "/rosout": _rosout,
    "/control": lambda ts, ns, m: _joints(ts, ns, "u_", m["applied"]),
    "/control/targets": lambda ts, ns, m: _joints(ts, ns, "a_", m["targets"]),
    "/pom": lambda ts, ns, m: _point(ts, ns, _xyz(m["pose"])),
    "/pom_true": lambda ts, ns, m: _point(ts, ns, _xyz(m["pose"])),
    "/reference": lambda ts, ns, m: _point_mm(ts, ns, m["waypoint_mm"]),
    "/reference/keypoint": lambda ts, ns, m: _point_mm(ts, ns, m["keypoint_mm"]),
    "/reference/error": lambda ts, ns, m: ts.types["std_msgs/msg/Float64"](data=float(m["error_mm"]) / 1000.0),
    "/trajectory": lambda ts, ns, m: _path(ts, ns, m["poses"]),
    "/mpc/best": lambda ts, ns, m: _path(ts, ns, m["poses"]),
}


def write_bag(scan: LogScan, out: Path) -> None:
    """The log as a rosbag2 folder ``out`` (MCAP storage), every message in file order."""
    ts = _typestore()
    from rosbags.rosbag2 import StoragePlugin, Writer
    present = {topic for topic, _ns, _m in scan.messages}
    by_source: dict[str, list[str]] = {}
    for topic, (_type, source) in ROS_TOPICS.items():
        if source in present:
            by_source.setdefault(source, []).append(topic)
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as bag:
        conns = {topic: bag.add_connection(topic, ROS_TOPICS[topic][0], typestore=ts)
                 for topics in by_source.values() for topic in topics}
        for source, ns, msg in scan.messages:
            for topic in by_source.get(source, ()):
                data = ts.serialize_cdr(_CONVERT[topic](ts, ns, msg), ROS_TOPICS[topic][0])
                bag.write(conns[topic], ns, data)


# -- npz and csv --------------------------------------------------------------------------

def step_arrays(scan: LogScan) -> dict[str, np.ndarray]:
    """One row per executed action (logs/reader.py's ``steps``): its control message, the
    observation after it (NaN where the log stops before it), and the MPC step's error where
    there was one (NaN elsewhere)."""
    err = {m["t"]: m["error_mm"] for m in scan.by_topic().get("reference", [])}
    done = steps(scan).all
    controls = [s.control for s in done]
    C = len(controls[0]["u"]) if controls else 0
    A = len(controls[0]["targets"]) if controls else 0

    def after(s: Step, key: str) -> list:
        v = None if s.after is None else s.after.get(key)
        return [float("nan")] * 3 if v is None else [float(x) for x in v] + [float("nan")] * (3 - len(v))

    return {"t": np.array([c["t"] for c in controls], dtype=np.int64),
            "phase": np.array([c["phase"] for c in controls], dtype=str),
            "u": np.array([c["u"] for c in controls], dtype=float).reshape(-1, C),
            "applied": np.array([c["applied"] for c in controls], dtype=float).reshape(-1, C),
            "targets": np.array([c["targets"] for c in controls], dtype=float).reshape(-1, A),
            "clipped": np.array([bool(c["clipped"]) for c in controls], dtype=bool),
            "z_mm": np.array([after(s, "z_mm") for s in done], dtype=float).reshape(-1, 3),
            "z_true_mm": np.array([after(s, "z_true_mm") for s in done], dtype=float).reshape(-1, 3),
            # /reference follows its step with the action count after it (the observation's t)
            "error_mm": np.array([err.get(c["t"] + 1, float("nan")) for c in controls], dtype=float)}


def dataset_arrays(session: Session) -> dict[str, np.ndarray]:
    d = session.load_dataset()
    C, dims = int(session.setup["control_dim"]), 3
    if d is None:
        return {"U": np.zeros((0, C)), "dZ": np.zeros((0, dims)), "phase": np.array([], dtype=str)}
    return {"U": np.asarray(d.U, dtype=float), "dZ": np.asarray(d.dZ, dtype=float), "phase": np.array(d.phase, dtype=str)}


def _columns(arrays: dict[str, np.ndarray]) -> tuple[list[str], list[np.ndarray]]:
    names, cols = [], []
    for key, a in arrays.items():
        if a.ndim == 1:
            names.append(key)
            cols.append(a)
        else:
            for j in range(a.shape[1]):
                names.append(f"{key}_{j}")
                cols.append(a[:, j])
    return names, cols


def write_csv(arrays: dict[str, np.ndarray], out: Path) -> None:
    names, cols = _columns(arrays)
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*cols):
            w.writerow(["" if isinstance(v, float | np.floating) and np.isnan(v) else
                        (repr(float(v)) if isinstance(v, float | np.floating) else
                         (int(v) if isinstance(v, np.bool_ | np.integer) else v)) for v in row])


def _save(arrays: dict[str, np.ndarray], out: Path, fmt: str) -> None:
    if fmt == "npz":
        with open(out, "wb") as f:  # a file object: numpy adds no suffix
            np.savez(f, **arrays)  # type: ignore[arg-type]  # numpy types **kwds as allow_pickle
    else:
        write_csv(arrays, out)


# -- the command --------------------------------------------------------------------------

def _session_of(log: Path) -> Path | None:
    folder = log.parent.parent
    return folder if log.parent.name == "runs" and (folder / "manifest.json").is_file() else None


def export(inputs: list[str], to: str, out_dir: str) -> Exported:
    """Export every log in ``inputs`` (and, for npz and csv, the dataset of each of their
    sessions) into ``out_dir``, as ``to`` says."""
    from selfid_cli.report.inputs import find_logs
    if to not in FORMATS:
        raise UserError(f"--to must be one of {', '.join(FORMATS)}, got {to!r}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder")
    logs = find_logs(inputs)
    suffix = {"ros2": "", "npz": ".npz", "csv": ".csv"}[to]
    jobs: dict[Path, tuple[str, Path]] = {}  # target -> (what, source)

    def plan(target: Path, what: str, source: Path) -> None:
        if target in jobs:
            raise UserError(f"{source} and {jobs[target][1]} would both be exported as {target}; export them apart")
        if target.exists():
            raise UserError(f"{target}: exists already; nothing was exported (choose another --out or remove it)")
        jobs[target] = (what, source)

    for log in logs:
        session = _session_of(log)
        prefix = f"{session.name}-" if session is not None else ""
        plan(out / f"{prefix}{log.stem}{'' if to == 'ros2' else '-steps'}{suffix}", "log", log)
        if to != "ros2" and session is not None and (out / f"{session.name}-dataset{suffix}") not in jobs:
            plan(out / f"{session.name}-dataset{suffix}", "dataset", session)
    scans = {src: scan_log(src) for what, src in jobs.values() if what == "log"}  # a bad log stops here
    if to == "ros2":
        _typestore()  # the extra missing: one line before anything is written
    out.mkdir(parents=True, exist_ok=True)
    written, notes = [], []
    for target, (what, src) in jobs.items():
        if what == "dataset":
            _save(dataset_arrays(Session.open(src)), target, to)
        elif to == "ros2":
            write_bag(scans[src], target)
        else:
            _save(step_arrays(scans[src]), target, to)
        if what == "log" and not scans[src].finished:
            notes.append(f"{src}: incomplete (its run was killed); exported up to its last whole record")
        written.append(target)
    return Exported(written, notes)
