"""Records of a hand as ``Series``: selfid's own MCAP logs (any backend) and the reference data.

``read_log``: one selfid log (explore, trace, transfer, `hardware characterize`; sim or real
hand) -> one episode. A step is an executed action (/control: the increment ``applied`` after
clipping, i.e. the control sent), between the last observation before it and the first after it
(/observation, the measured POM's x and y; never the simulator's true POM). Its time is the
control message's log time.

``read_reference``: one file of the real-hand reference data (/work/shared/reference/realhand,
README there: Azulay, Ben-David and Sintov, RA-L 2022, osheraz/haptic_pose_estimation) -> one
series of its episodes, positions in mm, dropping the first 2 transitions of each episode (grasp
settling) and the last 10 of one that ended in a drop or an overload, as its README says.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from selfid_cli.calibrate.series import Series
from selfid_cli.errors import UserError
from selfid_cli.logs.reader import scan_log, steps

REFERENCE_FILES = ("cyl30.npz", "sqr.npz", "ellipse.npz")
SETTLE_DROP = 2      # transitions dropped at an episode's start (the reference README)
END_DROP = 10        # ... and at the end of one that ended in a drop or an overload
_REF_ENDS = {"drop": "lost", "load": "stopped", "ok": "ok"}
_LOG_ENDS = {"finished": "ok", "step_budget": "ok", "grasp_lost": "lost", "grasp_weak": "stopped",
             "fault": "stopped", "interrupted": "cut", "crashed": "cut", "failed": "cut"}


@dataclasses.dataclass(frozen=True)
class LogSeries:
    """A log's steps and what they were: group = the hand it ran on ('BACKEND:PROFILE' when the
    backend's settings have a profile, as the simulator's: 'sim:ideal', 'sim:hardware'; else the
    backend's name: 'hardware' for the real hand), object = the object's name."""

    series: Series
    group: str
    object: str
    command: str


def _status(by_topic: dict[str, list[dict]]) -> str:
    for msg in by_topic.get("summary", []):
        if "status" in msg:
            return str(msg["status"])
    for ev in reversed(by_topic.get("event", [])):
        if ev.get("kind") == "trace_failed":
            return str(ev.get("data", {}).get("status", "fault"))
    return "interrupted"  # a log without an end: the run was cut


def _xy(obs: dict) -> list[float]:
    return [float(x) for x in obs["z_mm"][:2]]


def read_log(path: str | Path) -> LogSeries:
    """One selfid MCAP log as an episode (``LogError`` for a file that is no readable log;
    ``UserError`` for a log without a /run record or without steps)."""
    scan = scan_log(path)
    by_topic = scan.by_topic()
    if not by_topic.get("run"):
        raise UserError(f"{path}: not a selfid run log (no /run record)")
    info = by_topic["run"][0].get("info", {})
    cfg = info.get("config", {})
    backend = str(info.get("backend", cfg.get("backend", "?")))
    plant = cfg.get("plant")
    profile = plant.get("profile") if isinstance(plant, dict) else None  # a simulated hand's profile
    group = f"{backend}:{profile}" if profile else backend
    whole = steps(scan).whole
    if not whole:
        raise UserError(f"{path}: the log has no executed actions")
    u = [s.control.get("applied", s.control["u"]) for s in whole]
    z0 = [_xy(s.before) for s in whole]
    z1 = [_xy(s.after) for s in whole]
    t = [s.ns * 1e-9 for s in whole]
    phase = [str(s.control.get("phase", "")) for s in whole]
    status = _status(by_topic)
    tt = np.asarray(t)
    series = Series(np.asarray(u, float), np.asarray(z0), np.asarray(z1), t=tt - tt[0], phase=np.asarray(phase),
                    ends={0: _LOG_ENDS.get(status, "stopped")}, name=Path(path).name)
    return LogSeries(series, group, str(info.get("object", "?")), str(by_topic["run"][0].get("command", "?")))


def read_reference(path: str | Path) -> Series:
    """One reference-data file (``cyl30.npz`` ...) as a series of its episodes, trimmed as its
    README says; name: the file's stem. ``UserError`` naming the file if it is not one."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in ("obs", "nobs", "act", "time", "episode", "episode_end")}
    except (OSError, ValueError, KeyError) as exc:
        raise UserError(f"{path}: not a reference-data file (npz with obs, nobs, act, time, episode, "
                        f"episode_end): {exc}") from None
    ep, ends = arrays["episode"].astype(int), arrays["episode_end"]
    keep = np.ones(len(ep), bool)
    for e in np.unique(ep):
        ix = np.flatnonzero(ep == e)
        keep[ix[:SETTLE_DROP]] = False
        if e < len(ends) and ends[e] in ("drop", "load"):
            keep[ix[-END_DROP:]] = False
    return Series(arrays["act"][keep], arrays["obs"][keep, :2] * 1000.0, arrays["nobs"][keep, :2] * 1000.0,
                  ep[keep], arrays["time"][keep],
                  ends={int(e): _REF_ENDS.get(str(ends[e]), "stopped") for e in np.unique(ep[keep]) if e < len(ends)},
                  name=path.stem)


def reference_plans(path: str | Path) -> dict[int, np.ndarray]:
    """{episode: its controls (n, 2) in typical steps} of one reference-data file, to replay on the simulated hand (``rollout.record``'s ``plans``): every
    transition but the first SETTLE_DROP of an episode (the grasp settling; the simulated hand
    starts from its own settled grasp), the end kept (the replay then trims its own end as the
    reader trims the data's), divided by the typical step of the series ``read_reference`` reads."""
    from selfid_cli.calibrate.series import typical_step

    step = typical_step(read_reference(path).u)
    with np.load(Path(path), allow_pickle=False) as data:
        act, ep = data["act"], data["episode"].astype(int)
    return {int(e): act[ep == e][SETTLE_DROP:] / step for e in np.unique(ep)}


def reference_files(folder: str | Path) -> list[Path]:
    """The reference data's files in a folder (every ``*.npz``); ``UserError`` if there are none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"--reference {folder}: not a folder")
    files = sorted(folder.glob("*.npz"))
    if not files:
        raise UserError(f"--reference {folder}: no .npz files (the reference data's arrays) in it")
    return files
