"""Validated Protocol 2.0 transactions on the dynamixel-sdk's port (the SDK's own txRx is bypassed).

dynamixel-sdk 4.1 takes the first status packet that arrives as the answer: it checks neither
the reply's length nor its instruction, and a reply that comes just after its timeout is taken
by the next request, after which every read of that servo returns the previous request's answer
(issue 12). Here every transaction:

* drains the input before it sends (a late packet already in is thrown away, never read);
* takes as the answer only a status packet (instruction 0x55) with a good CRC, from the servo
  asked, with exactly the number of parameter bytes asked -- anything else is stale or garbage
  and is discarded;
* asks for a length no reply still on its way can have: every request whose reply has not come
  is remembered (servo, parameter bytes: ``pending``) until that servo's reply to it or to a
  later request is seen (a servo answers in order: once its reply to request r is in, none of
  its earlier ones is still on its way). A read asks for the smallest length >= its size that
  none of them has (the extra bytes dropped), so a reply later than all the tries -- of this
  transaction or an earlier one -- can never pass for the answer; a write or a ping, whose reply
  length is fixed, is preceded by a read of such a length when a reply of that length is still
  due from the servo (its answer proves that the older ones are in or lost);
* reads what has arrived before it looks at the deadline: a host stalled past the timeout while
  the reply was waiting still takes it;
* drains the input after a failed try as well;
* backs off a little before each retry (``BACKOFF_S`` times the attempt) and spends one retry of
  the step's budget (``budget``: None outside a step), so a bad line costs a step at most.

Write acknowledgements carry no parameters: a late one may be taken by a retry of the same
write only (it acknowledges the same bytes); settings that matter are read back.
Timeouts are the SDK's (``PortHandler.setPacketTimeout``: LATENCY_TIMER x 2 + the bytes' time).
"""

from __future__ import annotations

import select
import struct
import time
from typing import Any

from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.hardware.emulator.packets import HEADER, Instruction, crc16, packet, unstuff

BROADCAST = 0xFE
_MAX_LENGTH = 1024  # a length field above this is garbage, not a packet


class TransactionFailed(PlantFault):
    """No valid reply within the attempts (or the step's retry budget)."""


class Transport:
    ATTEMPTS = 4
    BACKOFF_S = 0.002

    def __init__(self, port: Any):
        self.port = port  # dynamixel_sdk.PortHandler, open
        self.sent = 0     # instruction packets sent since open (the emulator counts the same)
        self.stats = {"retries": 0, "timeouts": 0, "stale": 0, "bad_crc": 0, "drained_bytes": 0}
        self.budget: int | None = None  # retries left in this step (None: no step budget)
        self.audit: list[tuple[int, int, bytes]] | None = None  # (request index, id, params) accepted
        # replies still due: id -> {parameter bytes: index of the latest request that asked for them}
        self.pending: dict[int, dict[int, int]] = {}

    # -- bytes ------------------------------------------------------------------------------------
    def drain(self) -> None:
        while True:
            n = self.port.getBytesAvailable()
            if not n:
                return
            self.stats["drained_bytes"] += len(self.port.readPort(n))

    def note_sent(self) -> None:
        """Count a packet the SDK sent itself (sync write, broadcast)."""
        self.sent += 1

    def _send(self, pkt: bytes, expect: dict[int, int]) -> int:
        """Send ``pkt`` whose replies are ``expect`` (id -> parameter bytes); its request index."""
        self.drain()
        self.port.writePort(pkt)
        self.sent += 1
        for i, n in expect.items():
            self.pending.setdefault(i, {})[n] = self.sent - 1
        return self.sent - 1

    def _answered(self, sid: int, request: int) -> None:
        """Servo ``sid`` has answered ``request``: none of its replies up to it is still due."""
        due = self.pending.get(sid, {})
        for n in [n for n, r in due.items() if r <= request]:
            del due[n]

    MAX_EXTRA = 16  # a read asks for at most this many bytes more than its size

    def _length(self, ids: list[int], size: int) -> int | None:
        """The smallest length >= size that no reply still due from ``ids`` has (None: none free)."""
        for n in range(size, size + self.MAX_EXTRA + 1):
            if not any(n in self.pending.get(i, {}) for i in ids):
                return n
        return None

    def _wait(self) -> None:
        ser: Any = getattr(self.port, "ser", None)
        try:
            select.select([ser.fileno()], [], [], 0.005)
        except Exception:  # no file descriptor (a test double): poll
            time.sleep(0.0005)

    def _collect(self, want: dict[int, int], rx_len: int, request: int) -> tuple[dict[int, tuple[int, bytes]], set[int]]:
        """Status packets for ``want`` (id -> parameter bytes) until all are in or the timeout:
        ({id: (error, params)}, ids whose packet came garbled)."""
        self.port.setPacketTimeout(rx_len)
        buf = bytearray()
        got: dict[int, tuple[int, bytes]] = {}
        garbled: set[int] = set()
        while True:
            # what has arrived first, the deadline after: a host stalled past it while the reply
            # was waiting still takes the reply
            n = self.port.getBytesAvailable()
            if n:
                buf += bytes(self.port.readPort(n))
            self._parse(buf, want, got, garbled, request)
            if len(got) + len(garbled) >= len(want):
                break
            if self.port.isPacketTimeout():
                self.stats["timeouts"] += 1
                break
            if not n:
                self._wait()
        return got, garbled

    def _parse(self, buf: bytearray, want: dict[int, int], got: dict, garbled: set, request: int) -> None:
        while True:
            start = buf.find(HEADER)
            if start < 0:
                del buf[:max(0, len(buf) - 3)]  # keep a partial header
                return
            del buf[:start]
            if len(buf) < 7:
                return
            length = struct.unpack("<H", buf[5:7])[0]
            if length < 3 or length > _MAX_LENGTH:
                del buf[:4]  # not a packet: look for the next header
                continue
            if len(buf) < 7 + length:
                return
            pkt = bytes(buf[:7 + length])
            sid = pkt[4]
            if crc16(pkt[:-2]) != struct.unpack("<H", pkt[-2:])[0]:
                self.stats["bad_crc"] += 1
                del buf[:4]  # garbled: the next header may be inside it
                if sid in want and sid not in got:
                    garbled.add(sid)
                continue
            del buf[:7 + length]
            body = unstuff(pkt[7:-2])
            if len(body) < 2 or body[0] != Instruction.STATUS:
                self.stats["stale"] += 1  # not a status packet
                continue
            n = len(body) - 2
            if sid not in want or sid in got or n != want[sid]:
                self.stats["stale"] += 1  # a late answer to an earlier request, or not ours
                earlier = self.pending.get(sid, {}).get(n)
                if earlier is not None and earlier < request:
                    self._answered(sid, earlier)  # that one is in: it and the ones before it are not due
                continue
            got[sid] = (body[1], bytes(body[2:]))
            self._answered(sid, request)
            garbled.discard(sid)
            if self.audit is not None:
                self.audit.append((request, sid, bytes(body[2:])))

    # -- transactions --------------------------------------------------------------------------
    def _retry(self, attempt: int, what: str, ids: list[int]) -> None:
        """Before attempt ``attempt`` (>= 1): spend the budget, back off."""
        who = ", ".join(f"servo {i}" for i in ids)
        self.drain()  # what came garbled or late is not left for the next request
        if attempt >= self.ATTEMPTS:
            raise TransactionFailed(f"{who}: no valid reply to {what} after {self.ATTEMPTS} tries "
                                    "(check that servo's cable, connector and power)")
        if self.budget is not None:
            if self.budget <= 0:
                raise TransactionFailed(f"{who}: no valid reply to {what}, and this step's retries are spent "
                                        "(a noisy or loose bus: check the cables and connectors)")
            self.budget -= 1
        self.stats["retries"] += 1
        time.sleep(self.BACKOFF_S * attempt)  # a back-off, not a synchronisation: let the line settle

    def _free_length(self, ids: list[int], size: int, what: str) -> int:
        n = self._length(ids, size)
        if n is None:  # every length is still due from a servo: wait for the line, once
            self._quiet(ids)
            n = self._length(ids, size)
        if n is None:
            raise TransactionFailed(f"{', '.join(f'servo {i}' for i in ids)}: {what}: replies to "
                                    f"{self.MAX_EXTRA + 1} earlier requests are still due (a very slow or noisy "
                                    "bus: check the cables and connectors)")
        return n

    QUIET_S = 0.5  # how long a line with every read length still due is listened to

    def _quiet(self, ids: list[int]) -> None:
        """Take in what the line still brings for ``QUIET_S`` (late replies, accounted for)."""
        self.port.setPacketTimeoutMillis(self.QUIET_S * 1000)
        self._collect_until_timeout()

    def _collect_until_timeout(self) -> None:
        buf = bytearray()
        while not self.port.isPacketTimeout():
            n = self.port.getBytesAvailable()
            if n:
                buf += bytes(self.port.readPort(n))
                self._parse(buf, {}, {}, set(), self.sent)
            else:
                self._wait()

    def _resync(self, dxl_id: int, n: int, what: str) -> None:
        """Before a request with a fixed reply length ``n``: if a reply of that length is still due
        from the servo, read something of a free length first (its answer proves the older ones
        are in or lost)."""
        if n in self.pending.get(dxl_id, {}):
            self.read(dxl_id, 0, 2, f"{what} (the servo's late replies first)")

    def read(self, dxl_id: int, addr: int, size: int, what: str) -> tuple[int, bytes]:
        """(error byte, ``size`` bytes) of one register read."""
        for attempt in range(self.ATTEMPTS + 1):
            if attempt:
                self._retry(attempt, what, [dxl_id])
            n = self._free_length([dxl_id], size, what)
            req = self._send(packet(dxl_id, Instruction.READ, struct.pack("<HH", addr, n)), {dxl_id: n})
            got, _ = self._collect({dxl_id: n}, 11 + n, req)
            if dxl_id in got:
                error, params = got[dxl_id]
                return error, params[:size]
        raise AssertionError("unreachable")

    def write(self, dxl_id: int, addr: int, data: bytes, what: str) -> int:
        """The error byte of the acknowledgement of one register write."""
        for attempt in range(self.ATTEMPTS + 1):
            if attempt:  # (a late acknowledgement of this same write may be taken: it says the same)
                self._retry(attempt, what, [dxl_id])
            else:
                self._resync(dxl_id, 0, what)
            req = self._send(packet(dxl_id, Instruction.WRITE, struct.pack("<H", addr) + data), {dxl_id: 0})
            got, _ = self._collect({dxl_id: 0}, 11, req)
            if dxl_id in got:
                return got[dxl_id][0]
        raise AssertionError("unreachable")

    def ping(self, dxl_id: int, attempts: int = 3) -> tuple[int | None, bool]:
        """(model number or None, whether a garbled reply came: two servos with one id?)."""
        garbled_seen = False
        for _ in range(attempts):
            try:
                self._resync(dxl_id, 3, "a ping")
            except TransactionFailed:
                return None, garbled_seen
            req = self._send(packet(dxl_id, Instruction.PING, b""), {dxl_id: 3})
            got, garbled = self._collect({dxl_id: 3}, 14, req)
            if dxl_id in got:
                return struct.unpack("<H", got[dxl_id][1][:2])[0], garbled_seen
            garbled_seen = garbled_seen or bool(garbled)
        return None, garbled_seen

    def sync_read(self, ids: list[int], addr: int, size: int, what: str) -> dict[int, tuple[int, bytes]]:
        """{id: (error, ``size`` bytes)} for every id; the servos that did not answer are asked
        again (a new length each time), the others are kept."""
        out: dict[int, tuple[int, bytes]] = {}
        missing = list(ids)
        for attempt in range(self.ATTEMPTS + 1):
            if attempt:
                self._retry(attempt, what, missing)
            n = self._free_length(missing, size, what)
            req = self._send(packet(BROADCAST, Instruction.SYNC_READ, struct.pack("<HH", addr, n) + bytes(missing)),
                             {i: n for i in missing})
            got, _ = self._collect({i: n for i in missing}, (11 + n) * len(missing), req)
            for i, (error, params) in got.items():
                out[i] = (error, params[:size])
            missing = [i for i in missing if i not in out]
            if not missing:
                return out
        raise AssertionError("unreachable")
