"""Reading MCAP logs whole, and telling a log cut short from a damaged one.

``scan_log`` reads a file record by record (no seeking, so it works on the logs of killed
processes) and checks each: chunk CRCs, that every message decodes, that records fit the file.
A log whose writer was killed ends in a torn record or simply stops: it is *incomplete*, and
everything before the tear is returned. Anything else that does not read -- an empty file, a
file that is not MCAP, a bad record or checksum before the end, a finished file (MCAP magic at
its end) that does not read through to its footer -- is *corrupt*: ``LogError``, naming the file
and where.

Only the mcap package's public API is used: each top-level record (framed by its opcode and
length, as the MCAP specification lays them out) is decoded by ``mcap.stream_reader.StreamReader``,
which checks chunk CRCs and unpacks chunks; a record is handed to it followed by a synthetic
footer and the closing magic, so that the end of what it reads is the record's own end.

``steps`` pairs each executed action (/control) with the observations around it, one rule for
every reader of a log (the report, the hand statistics, the export).
"""

from __future__ import annotations

import dataclasses
import io
import json
from pathlib import Path
from typing import NamedTuple

from mcap.opcode import Opcode
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from selfid_cli.errors import UserError

MAGIC = b"\x89MCAP0\r\n"
_KNOWN = {int(op) for op in Opcode}
_READ = {Opcode.CHUNK, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.FOOTER}
# a footer record (opcode, length 20, summary start, summary offset start, summary CRC: zeros)
_END = bytes([Opcode.FOOTER]) + (20).to_bytes(8, "little") + bytes(20) + MAGIC


def _records(record: bytes, opcode: int) -> list:
    """The records in one top-level record (a chunk's, unpacked and CRC-checked; else itself)."""
    tail = MAGIC if opcode == Opcode.FOOTER else _END
    got = []
    for rec in StreamReader(io.BytesIO(record + tail), skip_magic=True, validate_crcs=True,
                            record_size_limit=None).records:
        got.append(rec)
    if opcode != Opcode.FOOTER:
        got.pop()  # the synthetic footer
    return got


class LogError(UserError):
    """A file that is not a readable MCAP log."""


@dataclasses.dataclass
class LogScan:
    """messages: (topic, log_time_ns, message) in file order; finished: the writer closed the
    file (it reads through to its footer); torn_at: the byte offset where an unfinished log stops."""

    path: Path
    messages: list[tuple[str, int, dict]]
    finished: bool
    torn_at: int | None = None

    def by_topic(self) -> dict[str, list[dict]]:
        """The messages grouped by topic (without the leading '/'), in file order."""
        out: dict[str, list[dict]] = {}
        for topic, _ns, msg in self.messages:
            out.setdefault(topic.lstrip("/"), []).append(msg)
        return out


def scan_log(path: str | Path) -> LogScan:
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LogError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not data:
        raise LogError(f"{path}: empty file (0 bytes), not a log")
    if not data.startswith(MAGIC):
        raise LogError(f"{path}: not an MCAP file (it does not start with the MCAP magic)")
    closed = len(data) >= 2 * len(MAGIC) and data.endswith(MAGIC)

    def corrupt(pos: int, why: str) -> LogError:
        return LogError(f"{path}: corrupt at byte {pos} of {len(data)}: {why}")

    channels: dict[int, str] = {}
    messages: list[tuple[str, int, dict]] = []
    pos = len(MAGIC)
    while pos < len(data):
        if len(data) - pos < 9 or pos + 9 + int.from_bytes(data[pos + 1:pos + 9], "little") > len(data):
            if closed:
                raise corrupt(pos, "a record runs past the end of a finished file")
            return LogScan(path, messages, False, pos)  # the writer was killed mid-write
        opcode, length = data[pos], int.from_bytes(data[pos + 1:pos + 9], "little")
        if opcode not in _KNOWN:
            raise corrupt(pos, f"unknown record type {opcode:#04x}")
        try:
            # schemas, indexes, statistics, metadata: nothing the report reads
            records = _records(data[pos:pos + 9 + length], opcode) if opcode in _READ else []
            if opcode == Opcode.FOOTER:
                if data[pos + 9 + length:] != MAGIC:
                    raise ValueError("the footer is not followed by the closing magic")
                return LogScan(path, messages, True)
        except Exception as exc:  # a bad chunk (CRC, compression) or record
            raise corrupt(pos, f"{Opcode(opcode).name.lower()} record: {exc or type(exc).__name__}") from None
        for rec in records:
            if isinstance(rec, Channel):
                channels[rec.id] = rec.topic
            elif isinstance(rec, Message):
                if rec.channel_id not in channels:
                    raise corrupt(pos, f"a message on channel {rec.channel_id}, which the log never defined")
                try:
                    messages.append((channels[rec.channel_id], rec.log_time, json.loads(rec.data)))
                except ValueError:
                    raise corrupt(pos, f"a message on {channels[rec.channel_id]} is not JSON") from None
        pos += 9 + length
    if closed:
        raise corrupt(pos, "no footer")
    return LogScan(path, messages, False, pos)


@dataclasses.dataclass(frozen=True)
class Step:
    """One executed action: its /control message and log time, the last /observation before it
    and the first after it (None: the log stops between the action and its observation)."""

    control: dict
    ns: int
    before: dict | None
    after: dict | None


class WholeStep(NamedTuple):
    """An action observed before and after."""

    control: dict
    ns: int
    before: dict
    after: dict


@dataclasses.dataclass(frozen=True)
class Steps:
    """A log's actions in file order, and the observation before the first (z_0; None if none)."""

    start: dict | None
    all: list[Step]

    @property
    def whole(self) -> list[WholeStep]:
        """The actions observed before and after (a torn log can end between a control and its
        observation)."""
        return [WholeStep(s.control, s.ns, s.before, s.after) for s in self.all
                if s.before is not None and s.after is not None]


def steps(scan: LogScan) -> Steps:
    """The log's executed actions, each between the last observation before its /control message
    and the first after it, in file order."""
    start: dict | None = None
    last: dict | None = None
    out: list[Step] = []
    pending: tuple[dict, int, dict | None] | None = None
    for topic, ns, msg in scan.messages:
        if topic == "/observation":
            if pending is not None:
                out.append(Step(pending[0], pending[1], pending[2], msg))
            elif last is None:
                start = msg
            pending, last = None, msg
        elif topic == "/control":
            if pending is not None:  # a control with no observation after it before the next
                out.append(Step(*pending, None))
            pending = (msg, ns, last)
    if pending is not None:
        out.append(Step(*pending, None))
    return Steps(start, out)
