"""The MCAP log of one command run: every control, observation, reference, plan and event.

Channels (JSON messages, jsonschema schemas)::

  /run              selfid.Run            once at the start: command, variant, seed, object, config
  /control          selfid.Control        every executed action: t, phase, u, applied, targets, clipped
  /observation      selfid.Observation    every POM observation: measured and (sim) true, mm
  /pom              foxglove.PoseInFrame  measured POM, metres, frame 'camera' (for Foxglove)
  /pom_true         foxglove.PoseInFrame  true POM (simulation only)
  /reference        selfid.Reference      at each MPC step: keypoint, nearest waypoint, error, gamma
  /trajectory       foxglove.PosesInFrame the keypoints of a trace, once at its start
  /mpc/best         foxglove.PosesInFrame the chosen rollout at each MPC step
  /mpc/rollouts     selfid.Rollouts       all Q rollouts (only with loop.log_all_rollouts)
  /event            selfid.Event          kind, message and data of each event
  /log              foxglove.Log          the same events as Foxglove log lines
  /summary          selfid.Summary        the run's metrics, at its end

The mapping from records to messages (``messages``), their encoding (``encode``) and the
channels with their schemas (``CHANNELS``, ``schema_data``) are defined here once; a live
stream (selfid_cli/logs/live.py) is handed, as the log's mirror, the very bytes written to
the file, with the same log time.

Crash safety: the writer flushes (finishes the chunk in progress and writes it out) after every
executed action's observation, so a killed process loses at most the step in flight. A file
that was never finished has no summary section; ``read_log`` reads it record by record up to
its torn tail, and tells such a file from a damaged one (selfid_cli.logs.reader). A power loss is
another matter: the flushes hand the data to the operating system, not the disk (an fsync a
step would cost milliseconds each); ``close`` fsyncs the finished file, and its folder's entry
for it is made durable with the session's other files (storage.made_in_place), so a command
that has ended has its whole log on disk.
"""

from __future__ import annotations

import json
import os
import shlex
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Protocol

from mcap.writer import CompressionType, Writer

from selfid_cli.core.records import ControlRecord, EventRecord, ObservationRecord, PlanRecord, Record, ReferenceRecord
from selfid_cli.logs.reader import scan_log
from selfid_cli.runs import signals
from selfid_cli.store import durable as storage

_VEC = {"type": "array", "items": {"type": "number"}}
_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
_POSE = {"type": "object", "properties": {
    "position": {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}},
    "orientation": {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}}}

SCHEMAS: dict[str, dict] = {
    "selfid.Run": {"type": "object", "properties": {"command": {"type": "string"}, "variant": {"type": "string"},
                                                     "seed": {"type": "integer"}, "info": {"type": "object"}}},
    "selfid.Control": {"type": "object", "properties": {
        "t": {"type": "integer"}, "phase": {"type": "string", "enum": ["explore", "adapt", "mpc", "script"]},
        "u": _VEC, "applied": _VEC, "targets": _VEC, "clipped": {"type": "boolean"}}},
    "selfid.Observation": {"type": "object", "properties": {
        "t": {"type": "integer"}, "z_mm": _VEC, "z_true_mm": {"type": ["array", "null"], "items": {"type": "number"}}}},
    "selfid.Reference": {"type": "object", "properties": {
        "t": {"type": "integer"}, "keypoint_index": {"type": "integer"}, "keypoint_mm": _VEC,
        "waypoint_mm": _VEC, "j_star": {"type": "integer"}, "error_mm": {"type": "number"},
        "error_true_mm": {"type": ["number", "null"]}, "gamma_mm": {"type": ["number", "null"]}}},
    "selfid.Rollouts": {"type": "object", "properties": {
        "t": {"type": "integer"}, "rollouts_mm": {"type": "array", "items": {"type": "array", "items": _VEC}}}},
    "selfid.Event": {"type": "object", "properties": {
        "t": {"type": "integer"}, "kind": {"type": "string"}, "message": {"type": "string"}, "data": {"type": "object"}}},
    "selfid.Summary": {"type": "object"},
    "foxglove.PoseInFrame": {"type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE}},
    "foxglove.PosesInFrame": {"type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"}, "poses": {"type": "array", "items": _POSE}}},
    "foxglove.Log": {"type": "object", "properties": {
        "timestamp": _TIME, "level": {"type": "integer"}, "message": {"type": "string"},
        "name": {"type": "string"}, "file": {"type": "string"}, "line": {"type": "integer"}}},
}

CHANNELS = {
    "/run": "selfid.Run", "/control": "selfid.Control", "/observation": "selfid.Observation",
    "/pom": "foxglove.PoseInFrame", "/pom_true": "foxglove.PoseInFrame", "/reference": "selfid.Reference",
    "/trajectory": "foxglove.PosesInFrame", "/mpc/best": "foxglove.PosesInFrame",
    "/mpc/rollouts": "selfid.Rollouts", "/event": "selfid.Event", "/log": "foxglove.Log",
    "/summary": "selfid.Summary",
}

_LOG_LEVEL = {"trace_failed": 4, "interrupted": 3, "update_triggered": 3}  # foxglove: 2 info, 3 warning, 4 error


def _stamp(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose_m(p_mm) -> dict:
    p = [float(x) / 1000.0 for x in p_mm] + [0.0] * (3 - len(p_mm))
    return {"position": {"x": p[0], "y": p[1], "z": p[2]}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def schema_data(schema_name: str) -> bytes:
    """The jsonschema of a schema, as every sink registers it."""
    return json.dumps(SCHEMAS[schema_name]).encode()


def encode(message: dict) -> bytes:
    """A message as it is written (strict JSON: store/durable.py's ``jsonable``)."""
    return json.dumps(storage.jsonable(message)).encode()


def messages(rec: Record, ns: int, frame: str = "camera") -> list[tuple[str, dict]]:
    """The (topic, message) pairs a record becomes, in the order they are written."""
    out: list[tuple[str, dict]] = []
    if isinstance(rec, ControlRecord):
        out.append(("/control", {"t": rec.t, "phase": rec.phase, "u": rec.u, "applied": rec.applied,
                                 "targets": rec.targets, "clipped": rec.clipped}))
    elif isinstance(rec, ObservationRecord):
        out.append(("/observation", {"t": rec.t, "z_mm": rec.z, "z_true_mm": rec.z_true}))
        out.append(("/pom", {"timestamp": _stamp(ns), "frame_id": frame, "pose": _pose_m(rec.z)}))
        if rec.z_true is not None:
            out.append(("/pom_true", {"timestamp": _stamp(ns), "frame_id": frame, "pose": _pose_m(rec.z_true)}))
    elif isinstance(rec, ReferenceRecord):
        out.append(("/reference", {"t": rec.t, "keypoint_index": rec.keypoint_index, "keypoint_mm": rec.keypoint,
                                   "waypoint_mm": rec.waypoint, "j_star": rec.j_star, "error_mm": rec.error,
                                   "error_true_mm": rec.error_true, "gamma_mm": rec.gamma}))
    elif isinstance(rec, PlanRecord):
        out.append(("/mpc/best", {"timestamp": _stamp(ns), "frame_id": frame,
                                  "poses": [_pose_m(p) for p in rec.best]}))
        if rec.rollouts is not None:
            out.append(("/mpc/rollouts", {"t": rec.t, "rollouts_mm": rec.rollouts}))
    elif isinstance(rec, EventRecord):
        out.append(("/event", {"t": rec.t, "kind": rec.kind, "message": rec.message, "data": rec.data}))
        out.append(("/log", {"timestamp": _stamp(ns), "level": _LOG_LEVEL.get(rec.kind, 2),
                             "message": f"[{rec.kind}] {rec.message}", "name": "selfid", "file": "", "line": 0}))
        if rec.kind == "trace_started":
            out.append(("/trajectory", {"timestamp": _stamp(ns), "frame_id": frame,
                                        "poses": [_pose_m(p) for p in rec.data.get("keypoints", [])]}))
    else:
        raise TypeError(f"not a record: {rec!r}")
    return out


def run_metadata(command: str, variant: str, seed: int, info: dict) -> dict[str, str]:
    """The log's metadata record: command, variant, seed, session, run, backend, object, selfid's
    version, git commit (empty outside a git checkout) and whether it was dirty, the command
    line and the platform."""
    origin = info.get("origin") or {}
    versions = info.get("versions") or {}
    dirty = origin.get("git_dirty")
    return {"command": command, "variant": variant, "seed": str(int(seed)), "session": str(info.get("session", "")),
            "run": str(info.get("run", "")), "backend": str(info.get("backend", "")),
            "object": str(info.get("object", "")), "selfid_version": str(versions.get("selfid") or ""),
            "git_commit": origin.get("git_commit") or "", "git_dirty": "" if dirty is None else str(dirty).lower(),
            "command_line": shlex.join(origin.get("argv") or []), "platform": origin.get("platform", ""),
            "python": origin.get("python", "")}


class Mirror(Protocol):
    """What else receives every message the log writes (the live stream)."""

    def publish(self, topic: str, log_time_ns: int, data: bytes) -> None: ...


class McapLog:
    """A sink that writes records to an MCAP file, flushing after every action's observation.

    ``mirror``, if given, is handed each message right after it is written: the same topic,
    log time and bytes.
    """

    def __init__(self, path: str | Path, frame_id: str = "camera", mirror: Mirror | None = None):
        self.path = Path(path)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="selfid")
        self._frame = frame_id
        self._mirror = mirror
        self._channels: dict[str, int] = {}
        for topic, schema_name in CHANNELS.items():
            sid = self._writer.register_schema(schema_name, "jsonschema", schema_data(schema_name))
            self._channels[topic] = self._writer.register_channel(topic, "json", sid)
        self._closed = False

    def write(self, topic: str, message: dict, log_time_ns: int | None = None) -> None:
        ns = time.time_ns() if log_time_ns is None else log_time_ns
        data = encode(message)
        with signals.critical():  # a stop signal waits for the message to be whole
            self._writer.add_message(self._channels[topic], log_time=ns, data=data, publish_time=ns)
        if self._mirror is not None:
            self._mirror.publish(topic, ns, data)

    def flush(self) -> None:
        with signals.critical():
            self._writer.flush()

    def run_info(self, command: str, variant: str, seed: int, info: dict) -> None:
        """The /run message, and the same run's identity as an MCAP metadata record ``selfid``
        (strings: what tools list without reading messages, e.g. ``mcap info``)."""
        self.write("/run", {"command": command, "variant": variant, "seed": int(seed), "info": info})
        self._writer.add_metadata("selfid", run_metadata(command, variant, seed, info))
        self.flush()

    def __call__(self, rec: Record, flush: bool = True) -> None:
        """Write a record; an observation is flushed unless ``flush`` is False (the caller flushes
        once what must reach the disk first has: the dataset point of an exploratory action)."""
        ns = time.time_ns()
        for topic, message in messages(rec, ns, self._frame):
            self.write(topic, message, ns)
        if isinstance(rec, EventRecord) or (flush and isinstance(rec, ObservationRecord)):
            self.flush()  # the flush policy: everything up to this observation (or event) is on disk

    def summary(self, metrics: dict) -> None:
        self.write("/summary", metrics)
        self.flush()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            with signals.critical(), storage.writing(self.path, "cannot finish the log"):
                try:
                    self._writer.finish()
                    self._file.flush()
                    os.fsync(self._file.fileno())
                finally:
                    self._file.close()
            storage.made_in_place(self.path)


def iter_log(path: str | Path) -> Iterator[tuple[str, int, dict]]:
    """(topic, log_time_ns, message) for every message in the file, in file order.

    A non-seeking read of the records one after another (selfid_cli.logs.reader): it works the same
    on finished files and on files of killed processes, where it stops at the torn tail (the
    step in flight); a damaged file raises ``LogError``.
    """
    yield from scan_log(path).messages


def read_log(path: str | Path) -> dict[str, list[dict]]:
    """All messages of a log grouped by topic (without the leading '/'), in file order."""
    return scan_log(path).by_topic()
