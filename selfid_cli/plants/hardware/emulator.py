"""A Dynamixel Protocol 2.0 servo emulator on a pseudo-terminal, faithful at the byte level.

It answers the real dynamixel-sdk as XM430 servos would: packets with CRC-16 and byte stuffing
(FF FF FD -> FF FF FD FD in both directions), PING, READ, WRITE, SYNC READ, SYNC WRITE, status
packets with error bits (the Alert bit when a hardware error is set), EEPROM writes refused with
an Access Error while torque is on, goal positions outside the position limits refused with a Data
Limit Error, and no answer at all when the port's baud rate is not the servos' (like a real bus).
Each servo moves toward its goal at its profile velocity and, past a contact point, draws current
in proportion to the squeeze until it stalls at its current limit.

Used by the tests and, through ``selfid hardware emulate`` (which prints the port to use), for
trying the hardware backend without a hand.
"""

from __future__ import annotations

import dataclasses
import os
import select
import struct
import termios
import time
import tty

from selfid_cli.plants.hardware.control_tables import XM430

HEADER = b"\xff\xff\xfd\x00"
INST_PING, INST_READ, INST_WRITE, INST_SYNC_READ, INST_SYNC_WRITE, INST_STATUS = 0x01, 0x02, 0x03, 0x82, 0x83, 0x55
ERR_RESULT, ERR_INSTRUCTION, ERR_CRC, ERR_RANGE, ERR_LENGTH, ERR_LIMIT, ERR_ACCESS = 1, 2, 3, 4, 5, 6, 7
ALERT = 0x80
BROADCAST = 0xFE
_BAUD_CODE = {9600: 0, 57600: 1, 115200: 2, 1000000: 3, 2000000: 4, 3000000: 5, 4000000: 6, 4500000: 7}
_TERMIOS_SPEED = {getattr(termios, f"B{b}"): b for b in _BAUD_CODE if hasattr(termios, f"B{b}")}


def _crc_table() -> list[int]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16 (polynomial 0x8005, init 0) of Dynamixel Protocol 2.0."""
    crc = 0
    for b in data:
        crc = ((crc << 8) ^ _CRC[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
    return crc


def stuff(payload: bytes) -> bytes:
    """Byte stuffing: FF FF FD -> FF FF FD FD (the header pattern never appears inside)."""
    out = bytearray()
    for b in payload:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(payload: bytes) -> bytes:
    out = bytearray()
    i = 0
    while i < len(payload):
        b = payload[i]
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF and i + 1 < len(payload) \
                and payload[i + 1] == 0xFD:
            i += 1  # drop the stuffed FD
        i += 1
    return bytes(out)


def packet(servo_id: int, instruction: int, body: bytes) -> bytes:
    """A complete Protocol 2.0 packet: header, id, length, stuffed instruction + body, CRC."""
    stuffed = stuff(bytes([instruction]) + body)
    head = HEADER + bytes([servo_id]) + struct.pack("<H", len(stuffed) + 2)
    crc = crc16(head + stuffed)
    return head + stuffed + struct.pack("<H", crc)


@dataclasses.dataclass
class EmulatedServo:
    """One XM430. Positions in ticks; ``contact_at`` (ticks) is where the finger meets the
    object, ``stiffness_mA_per_tick`` how fast the current rises past it."""

    id: int
    model_number: int = 1030
    position: float = 1000.0
    contact_at: float | None = None
    stiffness_mA_per_tick: float = 2.0
    max_rpm: float = 46.0

    def __post_init__(self):
        self.table = bytearray(256)
        self.hardware_error = 0
        self._w(XM430.reg("model_number"), self.model_number)
        self._w(XM430.reg("firmware_version"), 46)
        self._w(XM430.reg("id"), self.id)
        self._w(XM430.reg("baud_rate"), 1)
        self._w(XM430.reg("operating_mode"), 3)
        self._w(XM430.reg("current_limit"), 1193)
        self._w(XM430.reg("max_position_limit"), 4095)
        self._w(XM430.reg("min_position_limit"), 0)
        self._w(XM430.reg("goal_current"), 1193)
        self._w(XM430.reg("velocity_limit"), 265)
        self._w(XM430.reg("goal_position"), int(round(self.position)))
        self._w(XM430.reg("present_input_voltage"), 120)
        self._w(XM430.reg("present_temperature"), 30)
        self._sync_present(0.0, 0.0)

    # -- the control table ----------------------------------------------------------------
    def _w(self, reg: tuple[int, int], value: int) -> None:
        addr, size = reg
        self.table[addr:addr + size] = int(value).to_bytes(size, "little", signed=value < 0)

    def _r(self, reg: tuple[int, int], signed: bool = False) -> int:
        addr, size = reg
        return int.from_bytes(self.table[addr:addr + size], "little", signed=signed)

    @property
    def torque(self) -> bool:
        return self.table[XM430.reg("torque_enable")[0]] == 1

    def read(self, addr: int, length: int) -> bytes:
        self.table[XM430.reg("hardware_error_status")[0]] = self.hardware_error
        self._w(XM430.reg("model_number"), self.model_number)
        return bytes(self.table[addr:addr + length])

    READ_ONLY = ("model_number", "firmware_version", "hardware_error_status", "moving", "moving_status",
                 "present_current", "present_velocity", "present_position", "present_input_voltage", "present_temperature")
    MODES = (0, 1, 3, 4, 5, 16)

    def _field(self, name: str, addr: int, data: bytes) -> int | None:
        """The value a write of ``data`` at ``addr`` gives register ``name``, if it covers it."""
        a, size = XM430.reg(name)
        if addr <= a and a + size <= addr + len(data):
            return int.from_bytes(data[a - addr:a - addr + size], "little", signed=True)
        return None

    def write(self, addr: int, data: bytes) -> int:
        """Write ``data`` at ``addr``; returns the status error code (0 = ok), as an XM430 would."""
        if addr + len(data) > len(self.table) or not data:
            return ERR_ACCESS
        end = addr + len(data)
        for a, size in XM430.registers.values():  # a write must not cut a register in two
            if a < addr < a + size or a < end < a + size:
                return ERR_LENGTH
        for name in self.READ_ONLY:
            a, size = XM430.reg(name)
            if addr < a + size and a < end:
                return ERR_ACCESS
        if addr < XM430.eeprom_end and self.torque:
            return ERR_ACCESS  # EEPROM is writable only with torque off
        mode = self._field("operating_mode", addr, data)
        if mode is not None and mode not in self.MODES:
            return ERR_RANGE
        cur = self._field("current_limit", addr, data)
        if cur is not None and not 0 <= cur <= 1193:
            return ERR_RANGE
        vel = self._field("profile_velocity", addr, data)
        if vel is not None and not 0 <= vel <= self._r(XM430.reg("velocity_limit")):
            return ERR_LIMIT
        goal = self._field("goal_position", addr, data)
        if goal is not None:
            if self._r(XM430.reg("operating_mode")) in (4, 5):  # extended / current-based position:
                lo, hi = -1048575, 1048575                         # the position limits do not apply
            else:
                lo, hi = self._r(XM430.reg("min_position_limit")), self._r(XM430.reg("max_position_limit"))
            if not lo <= goal <= hi:
                return ERR_LIMIT
        self.table[addr:addr + len(data)] = data
        if self.hardware_error:  # a servo in shutdown keeps its torque off until rebooted
            self.table[XM430.reg("torque_enable")[0]] = 0
        return 0

    # -- physics ----------------------------------------------------------------------------
    def _sync_present(self, velocity: float, current_mA: float, profile: bool = False) -> None:
        self._w(XM430.reg("present_position"), int(round(self.position)))
        self._w(XM430.reg("present_velocity"), int(round(velocity)))
        self._w(XM430.reg("present_current"), int(round(current_mA / (XM430.current_unit_A * 1000))))
        self._w(XM430.reg("moving"), 1 if abs(velocity) > 10 else 0)  # Moving Threshold: 10 x 0.229 rpm
        self._w(XM430.reg("moving_status"), 0x02 if profile else 0x01)  # bit 1 profile ongoing, bit 0 in position

    def current_mA(self, position: float) -> float:
        if self.contact_at is None or position <= self.contact_at:
            return 0.0
        return self.stiffness_mA_per_tick * (position - self.contact_at)

    def advance(self, dt: float) -> None:
        if self.hardware_error:
            self.table[XM430.reg("torque_enable")[0]] = 0
        if not self.torque:
            self._sync_present(0.0, 0.0)
            return
        goal = self._r(XM430.reg("goal_position"), signed=True)
        prof = self._r(XM430.reg("profile_velocity"))
        rpm = min(self.max_rpm, prof * 0.229) if prof else self.max_rpm
        rate = rpm / 60.0 * XM430.ticks_per_rev  # ticks per second
        limit_mA = min(self._r(XM430.reg("current_limit")), self._r(XM430.reg("goal_current"))) * XM430.current_unit_A * 1000
        target = float(goal)
        if self.contact_at is not None and target > self.contact_at:
            # the finger squeezes the object: it stalls where the current reaches the limit
            stall = self.contact_at + limit_mA / self.stiffness_mA_per_tick
            target = min(target, stall)
        step = max(-rate * dt, min(rate * dt, target - self.position))
        self.position += step
        velocity = step / dt / XM430.ticks_per_rev * 60 / 0.229 if dt > 0 else 0.0
        self._sync_present(velocity, self.current_mA(self.position), profile=abs(target - self.position) > 0.5)


_SLOTS = 6  # per servo in shared memory: position, torque, hardware error, model number, set-position value, flag


class ServoView:
    """The test's view of one emulated servo, across the process boundary (shared memory)."""

    def __init__(self, shared, index: int):
        self._a = shared
        self._i = index * _SLOTS

    @property
    def position(self) -> float:
        return self._a[self._i]

    @position.setter
    def position(self, value: float) -> None:
        with self._a.get_lock():
            self._a[self._i + 4] = value
            self._a[self._i + 5] = 1.0

    @property
    def torque(self) -> bool:
        return self._a[self._i + 1] == 1.0

    @property
    def hardware_error(self) -> int:
        return int(self._a[self._i + 2])

    @hardware_error.setter
    def hardware_error(self, value: int) -> None:
        self._a[self._i + 2] = float(value)

    @property
    def model_number(self) -> int:
        return int(self._a[self._i + 3])

    @model_number.setter
    def model_number(self, value: int) -> None:
        self._a[self._i + 3] = float(value)


class Protocol2Emulator:
    """Emulated servos behind a pseudo-terminal; ``port`` is the name to give dynamixel-sdk.

    The servos run in a child process, so that nothing the test process does (a garbage
    collection, heavy numpy work) can delay a status packet past dynamixel-sdk's timeout, as a
    real servo would never be delayed. ``servos[id]`` reads and sets their state through shared
    memory; ``log`` holds the packets received ("rx") and sent ("tx").
    """

    def __init__(self, servos: list[EmulatedServo], baud: int = 57600, check_baud: bool = True):
        import multiprocessing as mp
        self._ctx = mp.get_context("fork")
        self._initial = servos
        self.baud = baud
        self.check_baud = check_baud
        self._shared = self._ctx.Array("d", _SLOTS * len(servos))
        self._order = [s.id for s in servos]
        self.servos = {s.id: ServoView(self._shared, k) for k, s in enumerate(servos)}
        for k, s in enumerate(servos):
            self._shared[k * _SLOTS] = s.position
            self._shared[k * _SLOTS + 3] = s.model_number
        self._log_q = self._ctx.Queue()
        self._log: list[tuple[str, bytes]] = []
        self._stop = self._ctx.Event()
        self._ready = self._ctx.Event()
        self._proc = None
        self.lock = self._shared.get_lock()
        self.port = ""

    @property
    def log(self) -> list[tuple[str, bytes]]:
        import queue
        while True:
            try:
                self._log.append(self._log_q.get(timeout=0.05))
            except queue.Empty:
                return self._log

    def __enter__(self) -> "Protocol2Emulator":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        self._stop.clear()
        self._ready.clear()
        self._proc = self._ctx.Process(target=_serve, name="dxl-emulator", daemon=True,
                                       args=(master, slave, self._initial, self._shared, self._order, self.baud,
                                             self.check_baud, self._stop, self._log_q, self._ready))
        self._proc.start()
        self._master, self._slave = master, slave
        if not self._ready.wait(timeout=10):  # the servos answer from the first packet on
            self.stop()
            raise RuntimeError("the servo emulator did not start")

    def stop(self) -> None:
        self._stop.set()
        if self._proc is not None:
            self._proc.join(timeout=3)
            if self._proc.is_alive():
                self._proc.kill()
            self._proc = None
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


def _serve(master, slave, servos, shared, order, baud, check_baud, stop, log_q, ready) -> None:
    """The emulator process: answer packets on ``master``, move the servos, mirror their state."""
    import gc
    # a forked child inherits the parent's whole heap: a full garbage collection would walk it
    # (tens of ms, copying pages) and delay an answer past the SDK's timeout, as no servo would
    gc.freeze()
    gc.disable()
    bus = _Bus({s.id: s for s in servos}, master, slave, baud, check_baud, log_q, shared, order)
    buf = bytearray()
    last = time.monotonic()
    ready.set()
    while not stop.is_set():
        r, _, _ = select.select([master], [], [], 0.002)
        now = time.monotonic()
        bus.exchange(now - last)
        last = now
        if not r:
            continue
        try:
            chunk = os.read(master, 4096)
        except OSError:
            return
        buf.extend(chunk)
        while True:
            start = buf.find(HEADER)
            if start < 0:
                del buf[:-3]
                break
            del buf[:start]
            if len(buf) < 7:
                break
            total = 7 + (buf[5] | (buf[6] << 8))
            if len(buf) < total:
                break
            pkt = bytes(buf[:total])
            del buf[:total]
            log_q.put(("rx", pkt))
            if bus.baud_ok():
                bus.handle(pkt)


class _Bus:
    """The servos on one line: packet handling (inside the emulator process)."""

    def __init__(self, servos: dict, master: int, slave: int, baud: int, check_baud: bool, log_q, shared, order):
        self.servos = servos
        self.master = master
        self.slave = slave
        self.baud = baud
        self.check_baud = check_baud
        self.log_q = log_q
        self.shared = shared
        self.order = order

    def exchange(self, dt: float) -> None:
        """Take the test's settings from shared memory, move the servos by dt, publish their state."""
        shared = self.shared
        with shared.get_lock():
            for k, sid in enumerate(self.order):
                s = self.servos[sid]
                base = k * _SLOTS
                if shared[base + 5] == 1.0:
                    s.position = shared[base + 4]
                    shared[base + 5] = 0.0
                s.hardware_error = int(shared[base + 2])
                s.model_number = int(shared[base + 3])
                if dt > 0:
                    s.advance(dt)
                shared[base] = s.position
                shared[base + 1] = 1.0 if s.torque else 0.0

    def baud_ok(self) -> bool:
        if not self.check_baud:
            return True
        try:
            speed = termios.tcgetattr(self.slave)[5]
        except termios.error:
            return True
        return _TERMIOS_SPEED.get(speed, None) == self.baud

    def send(self, data: bytes) -> None:
        self.log_q.put(("tx", data))
        os.write(self.master, data)

    def status(self, servo: EmulatedServo, error: int, params: bytes = b"") -> None:
        alert = ALERT if servo.hardware_error else 0
        self.exchange(0.0)  # what the test reads is up to date before the answer arrives
        self.send(packet(servo.id, INST_STATUS, bytes([error | alert]) + params))

    def handle(self, pkt: bytes) -> None:
        sid = pkt[4]
        crc_ok = crc16(pkt[:-2]) == struct.unpack("<H", pkt[-2:])[0]
        body = unstuff(pkt[7:-2])
        servo = self.servos.get(sid)
        if not crc_ok:
            if servo is not None:
                self.status(servo, ERR_CRC)
            return
        inst, params = body[0], body[1:]
        if inst == INST_PING:
            targets = [servo] if servo else (list(self.servos.values()) if sid == BROADCAST else [])
            for s in targets:
                self.status(s, 0, struct.pack("<HB", s.model_number, s.table[6]))
            return
        if inst == INST_SYNC_WRITE and sid == BROADCAST:
            if len(params) < 4:
                return
            addr, size = struct.unpack("<HH", params[:4])
            rest = params[4:]
            if len(rest) % (size + 1):
                return  # malformed: a real bus ignores it
            for i in range(0, len(rest), size + 1):
                s = self.servos.get(rest[i])
                if s is not None:
                    s.write(addr, rest[i + 1:i + 1 + size])
            return
        if inst == INST_SYNC_READ and sid == BROADCAST:
            if len(params) < 4:
                return
            addr, size = struct.unpack("<HH", params[:4])
            for i in params[4:]:
                s = self.servos.get(i)
                if s is not None:
                    self.status(s, 0, s.read(addr, size))
            return
        if servo is None:
            return  # not addressed to us: silence, as on a real bus
        if inst == INST_READ:
            if len(params) != 4:
                self.status(servo, ERR_LENGTH)
                return
            addr, size = struct.unpack("<HH", params)
            if addr + size > len(servo.table):
                self.status(servo, ERR_ACCESS)
                return
            self.status(servo, 0, servo.read(addr, size))
        elif inst == INST_WRITE:
            if len(params) < 3:
                self.status(servo, ERR_LENGTH)
                return
            addr = struct.unpack("<H", params[:2])[0]
            self.status(servo, servo.write(addr, params[2:]))
        else:
            self.status(servo, ERR_INSTRUCTION)
