"""The Dynamixel bus through dynamixel-sdk: connect, check, configure, sync write and read.

Register addresses come from control_tables (data, per servo family). Every call checks the
communication result and the status packet's error byte; problems become one-line errors:
``HardwareSetupError`` (a UserError: no port, wrong baud, missing id, wrong model) before the run,
``PlantFault`` (overload, hardware error, lost servo) during it.
"""

from __future__ import annotations

import contextlib
import struct
from collections.abc import Iterator
from typing import Any

from selfid_cli.core.plant import PlantFault
from selfid_cli.errors import UserError
from selfid_cli.plants.hardware.config import ServoConfig
from selfid_cli.plants.hardware.control_tables import (
    HARDWARE_ERROR_BITS,
    P1_ERROR_BITS,
    TABLES,
    ControlTable,
    Torque,
    decode_bits,
)
from selfid_cli.plants.hardware.portlock import OpenFailure, PortBusy, PortLock, exclusive, open_failure
from selfid_cli.plants.hardware.transport import Transport


class HardwareSetupError(UserError):
    """The hardware is not set up as the config says (port, baud, ids, models)."""


def _sdk():
    try:
        import dynamixel_sdk
    except ImportError:  # pragma: no cover - dynamixel-sdk is a dependency
        raise HardwareSetupError("the hardware backend needs dynamixel-sdk: pip install 'dynamixel-sdk>=4.1'") from None
    return dynamixel_sdk


class DynamixelBus:
    """The servos of one Model O on one serial port."""

    def __init__(self, cfg: ServoConfig):
        self.cfg = cfg
        self.table: ControlTable = TABLES[cfg.model]
        self.ids = [m.id for m in cfg.motors]
        # dynamixel-sdk has no type hints: its PortHandler and PacketHandler, once open()
        self.port: Any | None = None
        self.ph: Any | None = None
        self.last_errors: dict[int, int] = {}  # Protocol 1.0: error bits of the status packets since the last check
        # Protocol 2.0: validated transactions on the SDK's port (transport.py), not the SDK's txRx
        self.tx: Transport | None = None
        self.garbled: set[int] = set()  # ids whose ping replies came garbled (two servos, one id?)

    # -- connection -------------------------------------------------------------------------
    def open(self) -> None:
        sdk = _sdk()
        self.lock = PortLock(self.cfg.port)
        self.lock.acquire()  # one selfid per port: a second one is refused, naming the first
        self.port = sdk.PortHandler(self.cfg.port)
        failure = OpenFailure("")
        try:
            opened = self.port.openPort()
        except Exception as exc:  # pyserial raises on a missing device, a busy one, no permission
            opened, failure = False, open_failure(self.cfg.port, exc)
        if not opened:
            self.port = None
            self.lock.release()
            if failure.busy:  # held by another program
                raise PortBusy(failure.reason)
            reason = failure.reason
            raise HardwareSetupError(f"cannot open the servo port {self.cfg.port}{': ' + reason if reason else ''} "
                                     "(is the U2D2 plugged in? is servos.port right?)")
        if not self.port.setBaudRate(self.cfg.baud):
            self.close_port()
            raise HardwareSetupError(f"{self.cfg.port}: baud rate {self.cfg.baud} refused by the port")
        self.ph = sdk.PacketHandler(self.cfg.protocol)
        exclusive(self.port.ser.fileno())  # and no other program opens it meanwhile (TIOCEXCL)
        if self.cfg.protocol == 2.0:
            self.tx = Transport(self.port)

    def close_port(self) -> None:
        self.tx = None
        if self.port is not None:
            try:
                exclusive(self.port.ser.fileno(), on=False)
                self.port.closePort()
            finally:
                self.port = None
                self.lock.release()

    def _result(self, what: str, dxl_id: int, comm: int, error: int) -> None:
        sdk = _sdk()
        if comm != sdk.COMM_SUCCESS:
            assert self.ph is not None  # open() first
            raise PlantFault(f"servo {dxl_id}: {what} failed: {self.ph.getTxRxResult(comm)}")
        if error:
            self.last_errors[dxl_id] = error
            code = error & 0x7F if self.cfg.protocol == 2.0 else error
            # Protocol 2.0: bit 7 (Alert) only says a hardware error is set; hardware_errors() reads it
            if code:
                assert self.ph is not None  # open() first
                raise PlantFault(f"servo {dxl_id}: {what}: {self.ph.getRxPacketError(code)}")

    def ping(self) -> tuple[dict[int, int], list[int]]:
        """Ping every configured id: ({id: model number}, [ids that did not answer])."""
        sdk = _sdk()
        assert self.ph is not None  # open() first
        found, missing = {}, []
        for i in self.ids:
            if self.tx is not None:  # three tries: one lost reply is not a missing servo
                number, garbled = self.tx.ping(i)
                if garbled:
                    self.garbled.add(i)
                if number is None:
                    missing.append(i)
                else:
                    found[i] = number
                continue
            model, comm, _err = self.ph.ping(self.port, i)
            if comm == sdk.COMM_SUCCESS:
                found[i] = model
            else:
                missing.append(i)
        return found, missing

    def check(self) -> None:
        """Ping all, check the model numbers and latched errors; raise HardwareSetupError on the
        first problem (plants/hardware/setupcheck.py)."""
        from selfid_cli.plants.hardware.setupcheck import check_servos
        check_servos(self)

    # -- register access ----------------------------------------------------------------------
    def write(self, dxl_id: int, name: str, value: int) -> None:
        assert self.ph is not None  # open() first
        addr, size = self.table.reg(name)
        raw = int(value) & ((1 << (8 * size)) - 1)
        if self.tx is not None:
            error = self.tx.write(dxl_id, addr, raw.to_bytes(size, "little"), f"write {name}")
            self._result(f"write {name}", dxl_id, _sdk().COMM_SUCCESS, error)
            return
        fn = {1: self.ph.write1ByteTxRx, 2: self.ph.write2ByteTxRx, 4: self.ph.write4ByteTxRx}[size]
        comm, error = fn(self.port, dxl_id, addr, raw)
        self._result(f"write {name}", dxl_id, comm, error)

    def read(self, dxl_id: int, name: str, signed: bool = False) -> int:
        sdk = _sdk()
        assert self.ph is not None  # open() first
        addr, size = self.table.reg(name)
        if self.tx is not None:
            error, data = self.tx.read(dxl_id, addr, size, f"read {name}")
            self._result(f"read {name}", dxl_id, sdk.COMM_SUCCESS, error)
            value = int.from_bytes(data, "little")
        else:
            fn = {1: self.ph.read1ByteTxRx, 2: self.ph.read2ByteTxRx, 4: self.ph.read4ByteTxRx}[size]
            for attempt in range(self.READ_ATTEMPTS):
                value, comm, error = fn(self.port, dxl_id, addr)
                if comm == sdk.COMM_SUCCESS or attempt == self.READ_ATTEMPTS - 1:
                    break
            self._result(f"read {name}", dxl_id, comm, error)
        if signed and value >= 1 << (8 * size - 1):
            value -= 1 << (8 * size)
        return value

    # -- setup --------------------------------------------------------------------------------
    def force_limit_raw(self) -> int:
        t = self.table
        if t.protocol == 2.0:
            return int(round(self.cfg.force_limit * t.stall_current_A / t.current_unit_A))
        return int(round(self.cfg.force_limit * t.torque_limit_max))

    def configure(self, limits: dict[int, tuple[int, int]]) -> None:
        """Torque off, write the EEPROM settings (mode, limits; each read back), then the RAM
        ones (profile velocity, goal current or torque limit). Torque stays off: the plant turns
        it on (``HardwarePlant._torque_on``) once the goals are the present positions.

        ``limits``: id -> (lowest, highest) goal in ticks, the calibrated range; on Protocol 2.0
        they go into the servo's own position limits too, so it refuses anything outside.
        """
        t = self.table
        for i in self.ids:
            self.write(i, "torque_enable", Torque.OFF)
        for i in self.ids:
            lo, hi = limits[i]
            if t.protocol == 2.0:
                assert t.position_mode is not None  # every Protocol 2.0 table names its operating mode
                # (in current-based position mode the servo ignores its position limits: the
                # plant's own clipping and write_goals' check are what keep goals in range)
                eeprom = {"operating_mode": t.position_mode, "current_limit": self.force_limit_raw(),
                          "min_position_limit": lo, "max_position_limit": hi}
            else:
                eeprom = {"cw_angle_limit": lo, "ccw_angle_limit": hi}
            for name, value in eeprom.items():  # EEPROM wears: write only what differs
                if self.read(i, name) != value:
                    self.write(i, name, value)
                    if self.read(i, name) != value:  # read back: an acknowledgement is not a value
                        raise PlantFault(f"servo {i}: {name} did not take {value} (the bus or the servo "
                                         "misbehaves: check the cable, then power-cycle the hand)")
        self.set_speed(self.ids, self.cfg.profile_velocity_rpm)
        for i in self.ids:
            self.write(i, "goal_current" if t.protocol == 2.0 else "torque_limit", self.force_limit_raw())

    def set_speed(self, ids: list[int], rpm: float) -> None:
        """The speed limit of the servos' moves to their goals (XM: Profile Velocity; RAM)."""
        speed, t = max(1, int(round(rpm / self.table.speed_unit_rpm))), self.table
        for i in ids:
            self.write(i, "profile_velocity" if t.protocol == 2.0 else "moving_speed", speed)

    def torque_on(self, goals: dict[int, int]) -> None:
        """Set goals to where each servo is, then enable torque (no jump when torque comes on)."""
        for i in self.ids:
            self.write(i, "goal_position", goals[i])
            self.write(i, "torque_enable", Torque.ON)

    def torque_off(self) -> list[str]:
        """Release every servo, trying all of them (twice) even if some fail, then a broadcast
        torque-off; returns the servos that did not confirm."""
        if self.port is None or self.ph is None:
            return []
        # an interrupted transaction (Ctrl-C while waiting for a reply) leaves the SDK's port
        # marked busy: every later write would fail with "Port is in use!"
        self.port.is_using = False
        try:
            self.port.clearPort()
        except Exception:
            pass
        failures: dict[int, str] = {}
        interrupted: BaseException | None = None  # raised again once every servo has been tried
        for i in self.ids:
            for _ in range(2):
                try:
                    self.write(i, "torque_enable", Torque.OFF)
                    failures.pop(i, None)
                    break
                except BaseException as exc:  # keep going, even on Ctrl-C: every servo must be tried
                    if not isinstance(exc, Exception):
                        interrupted = interrupted or exc
                    failures[i] = f"servo {i}: {exc or type(exc).__name__}"
                    self.port.is_using = False
        try:  # and once more to everyone at once (no status packets for a broadcast)
            addr, _size = self.table.reg("torque_enable")
            self.port.is_using = False
            self.ph.write1ByteTxOnly(self.port, _sdk().BROADCAST_ID, addr, Torque.OFF)
            if self.tx is not None:
                self.tx.note_sent()
        except BaseException as exc:
            if not isinstance(exc, Exception):
                interrupted = interrupted or exc
        if interrupted is not None:
            raise interrupted
        return list(failures.values())

    # -- the hot path -------------------------------------------------------------------------
    def write_goals(self, goals: dict[int, int], limits: dict[int, tuple[int, int]] | None = None) -> None:
        """Sync write of goal positions (ticks); any goal outside ``limits`` is refused unsent."""
        sdk = _sdk()
        for i, g in goals.items():
            if limits is not None and not limits[i][0] <= g <= limits[i][1]:
                raise PlantFault(f"goal {g} for servo {i} is outside its calibrated travel {limits[i]}; not sent")
        addr, size = self.table.reg("goal_position")
        group = sdk.GroupSyncWrite(self.port, self.ph, addr, size)
        payload = b""
        for i, g in goals.items():
            data = struct.pack("<i" if size == 4 else "<H", int(g))
            payload += bytes([i]) + data
            group.addParam(i, list(data))
        # dynamixel-sdk 4.1 never byte-stuffs what it sends (shared/reference/NOTES.md): refuse a
        # payload holding the header pattern rather than let the servo misread it
        if b"\xff\xff\xfd" in payload:
            raise PlantFault(f"goal payload {payload.hex()} contains FF FF FD; not sent")
        if self.tx is not None:
            self.tx.drain()  # nothing late left to meet the next read
        comm = group.txPacket()
        if self.tx is not None:
            self.tx.note_sent()
        if comm != sdk.COMM_SUCCESS:
            assert self.ph is not None  # open() first
            raise PlantFault(f"sync write of goal positions failed: {self.ph.getTxRxResult(comm)}")

    READ_ATTEMPTS = 3  # a status packet lost on the bus is read again (reads are idempotent)

    STEP_RETRIES = 16  # Protocol 2.0: retries one step may spend in all (transport.py)

    @contextlib.contextmanager
    def step(self) -> Iterator[None]:
        """One step's transactions share a retry budget: a bad line costs a step, not the run."""
        if self.tx is None:
            yield
            return
        self.tx.budget = self.STEP_RETRIES
        try:
            yield
        finally:
            if self.tx is not None:
                self.tx.budget = None

    def read_state(self) -> dict[int, tuple[int, int, bool]]:
        """{id: (present position ticks, load (signed raw current or load), moving)}."""
        if self.tx is not None:
            return self._read_state()  # the transport retries, servo by servo
        for attempt in range(self.READ_ATTEMPTS):
            try:
                return self._read_state()
            except PlantFault:
                if attempt == self.READ_ATTEMPTS - 1:
                    raise
        raise AssertionError("unreachable")

    def _read_state(self) -> dict[int, tuple[int, int, bool]]:
        sdk = _sdk()
        out = {}
        if self.table.protocol == 2.0:
            start = self.table.reg("moving")[0]
            end = sum(self.table.reg("present_position"))
            if self.tx is not None:
                return self._state_from(self.tx.sync_read(self.ids, start, end - start, "the state read"), start)
            group = sdk.GroupSyncRead(self.port, self.ph, start, end - start)
            for i in self.ids:
                group.addParam(i)
            comm = group.txRxPacket()
            if comm != sdk.COMM_SUCCESS:
                assert self.ph is not None  # open() first
                raise PlantFault(f"sync read of the servo states failed: {self.ph.getTxRxResult(comm)}")
            for i in self.ids:
                if not group.isAvailable(i, start, end - start):
                    raise PlantFault(f"servo {i} did not answer the sync read")
                moving = group.getData(i, start, 1)
                # Moving Status bit 1: the motion profile is still running (a servo that is still
                # accelerating may not yet report Moving)
                profile = group.getData(i, start + 1, 1) & 0x02
                a, s = self.table.reg("present_current")
                cur = group.getData(i, a, s)
                cur = cur - (1 << 16) if cur >= 1 << 15 else cur
                a, s = self.table.reg("present_position")
                pos = group.getData(i, a, s)
                pos = pos - (1 << 32) if pos >= 1 << 31 else pos
                out[i] = (pos, cur, bool(moving or profile))
        else:
            for i in self.ids:
                pos = self.read(i, "present_position")
                load = self.read(i, "present_load")
                load = -(load & 0x3FF) if load & 0x400 else load & 0x3FF
                out[i] = (pos, load, bool(self.read(i, "moving")))
        return out

    def _state_from(self, replies: dict[int, tuple[int, bytes]], start: int) -> dict[int, tuple[int, int, bool]]:
        out = {}
        for i, (error, data) in replies.items():
            self._result("the state read", i, _sdk().COMM_SUCCESS, error)
            f = {n: int.from_bytes(data[a - start:a - start + k], "little", signed=n.startswith("present"))
                 for n, (a, k) in ((n, self.table.reg(n)) for n in ("moving", "moving_status", "present_current",
                                                                    "present_position"))}
            # Moving Status bit 1: the motion profile still runs (an accelerating servo may not yet report Moving)
            out[i] = (f["present_position"], f["present_current"], bool(f["moving"] or f["moving_status"] & 0x02))
        return out

    def hardware_errors(self) -> dict[int, list[str]]:
        """Hardware errors (overload, overheating, ...) of the servos that report one."""
        out = {}
        if self.table.protocol == 2.0:
            for i in self.ids:
                v = self.read(i, "hardware_error_status")
                if v:
                    out[i] = decode_bits(v, HARDWARE_ERROR_BITS)
        else:
            for i, err in self.last_errors.items():
                bits = decode_bits(err, P1_ERROR_BITS)
                if bits:
                    out[i] = bits
            self.last_errors.clear()
        return out

    def load_fraction(self, raw: int) -> float:
        """A present current (XM) or load (MX/RX) as a fraction of the configured limit."""
        return abs(raw) / max(1, self.force_limit_raw())
