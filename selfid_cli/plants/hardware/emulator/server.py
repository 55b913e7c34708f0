"""The emulator process behind a pseudo-terminal (``Protocol2Emulator``, ``_serve``, ``_Bus``)
and the test's view of its servos through shared memory (``ServoView``)."""

from __future__ import annotations

import enum
import os
import select
import struct
import termios
import time
import tty

from selfid_cli.plants.hardware.control_tables import XM430
from selfid_cli.plants.hardware.emulator.packets import (
    ALERT,
    BROADCAST,
    HEADER,
    Instruction,
    StatusError,
    crc16,
    packet,
    unstuff,
)
from selfid_cli.plants.hardware.emulator.servo import EmulatedServo

_BAUD_RATES = (9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000)  # the XM430's
_TERMIOS_SPEED = {getattr(termios, f"B{b}"): b for b in _BAUD_RATES if hasattr(termios, f"B{b}")}


class _Slot(enum.IntEnum):
    """The doubles each servo has in shared memory; two counters follow the last servo's."""

    POSITION = 0        # published by the emulator at each cycle: present position, ticks
    TORQUE = 1          # published: 1.0 while torque is on
    MOVING = 2          # published: 1.0 while it moves or its motion profile runs
    HARDWARE_ERROR = 3  # set by the test: Hardware Error Status bits
    MODEL_NUMBER = 4    # set by the test
    SET_POSITION = 5    # set by the test: a position to jump to, ticks ...
    SET_PENDING = 6     # ... 1.0 until the emulator has taken it


_SLOTS = len(_Slot)
# settings requested by the test / applied by the emulator, counted: the emulator copies the first
# to the second in the same locked cycle that takes the settings, so applied >= n means the n-th is in effect
_REQUESTED, _APPLIED = 0, 1


class ServoView:
    """One emulated servo seen from the test's process, through shared memory.

    ``position`` (ticks), ``torque`` and ``moving`` are what the emulator published at its last
    cycle (cycles are at most 2 ms apart while it gets the CPU, and one runs just before each
    status packet). Setting ``position`` (a jump, as if the horn were turned by hand),
    ``hardware_error`` or ``model_number`` returns once the emulator process has applied it, so
    whatever the test sends or reads next sees it (do not set one while holding
    ``Protocol2Emulator.lock``: the emulator could not take it).
    """

    def __init__(self, emu: Protocol2Emulator, index: int):
        self._emu = emu
        self._i = index * _SLOTS

    def _get(self, slot: _Slot) -> float:
        return self._emu._shared[self._i + slot]

    def _set(self, values: dict[_Slot, float]) -> None:
        self._emu._apply(self._i, values)

    @property
    def position(self) -> float:
        return self._get(_Slot.POSITION)

    @position.setter
    def position(self, value: float) -> None:
        self._set({_Slot.SET_POSITION: value, _Slot.SET_PENDING: 1.0})

    @property
    def torque(self) -> bool:
        return self._get(_Slot.TORQUE) == 1.0

    @property
    def moving(self) -> bool:
        return self._get(_Slot.MOVING) == 1.0

    @property
    def hardware_error(self) -> int:
        return int(self._get(_Slot.HARDWARE_ERROR))

    @hardware_error.setter
    def hardware_error(self, value: int) -> None:
        self._set({_Slot.HARDWARE_ERROR: float(value)})

    @property
    def model_number(self) -> int:
        return int(self._get(_Slot.MODEL_NUMBER))

    @model_number.setter
    def model_number(self, value: int) -> None:
        self._set({_Slot.MODEL_NUMBER: float(value)})


class Protocol2Emulator:
    """Emulated servos behind a pseudo-terminal; ``port`` is the name to give dynamixel-sdk.

    The servos run in a child process, so that nothing the test process does (a garbage
    collection, heavy numpy work) can delay a status packet past dynamixel-sdk's timeout, as a
    real servo would never be delayed. ``servos[id]`` reads and sets their state through shared
    memory (``ServoView``); ``wait_until`` waits for a state the emulator reaches in its own time
    (a motion to end, a packet to be logged); ``log`` holds the packets received ("rx") and sent
    ("tx") so far.
    """

    def __init__(self, servos: list[EmulatedServo], baud: int = 57600, check_baud: bool = True):
        import multiprocessing as mp
        self._ctx = mp.get_context("fork")
        self._initial = servos
        self.baud = baud
        self.check_baud = check_baud
        self._shared = self._ctx.Array("d", _SLOTS * len(servos) + 2)
        self.lock = self._shared.get_lock()
        self._counters = _SLOTS * len(servos)  # where _REQUESTED and _APPLIED are
        self._order = [s.id for s in servos]
        for k, s in enumerate(servos):
            self._shared[k * _SLOTS + _Slot.POSITION] = s.position
            self._shared[k * _SLOTS + _Slot.MODEL_NUMBER] = s.model_number
        self.servos = {s.id: ServoView(self, k) for k, s in enumerate(servos)}
        self._log_q = self._ctx.Queue()
        self._log: list[tuple[str, bytes]] = []
        self._stop = self._ctx.Event()
        self._ready = self._ctx.Event()
        self._proc: mp.process.BaseProcess | None = None
        self.port = ""

    @property
    def log(self) -> list[tuple[str, bytes]]:
        """The packets logged so far (the emulator's queue delivers them a little later than the
        bytes on the line: wait for one with ``wait_until``)."""
        import queue
        while True:
            try:
                self._log.append(self._log_q.get_nowait())
            except queue.Empty:
                return self._log

    def wait_until(self, condition, timeout: float = 10.0, what: str = "the emulated servos") -> None:
        """Block until ``condition()`` is true, polling every millisecond; TimeoutError after
        ``timeout`` seconds. ``condition`` runs without ``lock`` (take it for a consistent view of
        several servos, briefly: the emulator waits for it)."""
        deadline = time.monotonic() + timeout
        while not condition():
            if self._proc is not None and not self._proc.is_alive():
                raise RuntimeError(f"the servo emulator process exited while waiting for {what}")
            if time.monotonic() > deadline:
                raise TimeoutError(f"waited {timeout:g} s for {what}")
            time.sleep(0.001)

    def _apply(self, offset: int, values: dict[_Slot, float]) -> None:
        """Write settings of the servo at ``offset``; return once the emulator has applied them
        (at once before start: the emulator takes them as it starts)."""
        shared, counters = self._shared, self._counters
        with self.lock:
            for slot, value in values.items():
                shared[offset + slot] = value
            requested = shared[counters + _REQUESTED] + 1
            shared[counters + _REQUESTED] = requested
        if self._proc is not None:
            self.wait_until(lambda: shared[counters + _APPLIED] >= requested, what="the emulator to apply a setting")

    def __enter__(self) -> Protocol2Emulator:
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
    bus.exchange(0.0)  # the settings made before start are in effect from the first packet on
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
        """Take the test's settings from shared memory, move the servos by dt (s), publish their
        state, and count the settings as applied -- all in one locked step."""
        shared = self.shared
        with shared.get_lock():
            for k, sid in enumerate(self.order):
                s = self.servos[sid]
                base = k * _SLOTS
                if shared[base + _Slot.SET_PENDING] == 1.0:
                    s.position = shared[base + _Slot.SET_POSITION]
                    shared[base + _Slot.SET_PENDING] = 0.0
                s.hardware_error = int(shared[base + _Slot.HARDWARE_ERROR])
                s.model_number = int(shared[base + _Slot.MODEL_NUMBER])
                if dt > 0:
                    s.advance(dt)
                shared[base + _Slot.POSITION] = s.position
                shared[base + _Slot.TORQUE] = 1.0 if s.torque else 0.0
                shared[base + _Slot.MOVING] = 1.0 if s.moving else 0.0
            counters = len(self.order) * _SLOTS
            shared[counters + _APPLIED] = shared[counters + _REQUESTED]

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

    def status(self, servo: EmulatedServo, error: StatusError, params: bytes = b"") -> None:
        alert = ALERT if servo.hardware_error else 0
        self.exchange(0.0)  # what the test reads is up to date before the answer arrives
        self.send(packet(servo.id, Instruction.STATUS, bytes([error | alert]) + params))

    def handle(self, pkt: bytes) -> None:
        sid = pkt[4]
        crc_ok = crc16(pkt[:-2]) == struct.unpack("<H", pkt[-2:])[0]
        body = unstuff(pkt[7:-2])
        servo = self.servos.get(sid)
        if not crc_ok:
            if servo is not None:
                self.status(servo, StatusError.CRC)
            return
        inst, params = body[0], body[1:]
        if inst == Instruction.PING:
            targets = [servo] if servo else (list(self.servos.values()) if sid == BROADCAST else [])
            for s in targets:
                self.status(s, StatusError.NONE, struct.pack("<HB", s.model_number, s.read(*XM430.reg("firmware_version"))[0]))
            return
        if inst == Instruction.SYNC_WRITE and sid == BROADCAST:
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
        if inst == Instruction.SYNC_READ and sid == BROADCAST:
            if len(params) < 4:
                return
            addr, size = struct.unpack("<HH", params[:4])
            for i in params[4:]:
                s = self.servos.get(i)
                if s is not None:
                    self.status(s, StatusError.NONE, s.read(addr, size))
            return
        if servo is None:
            return  # not addressed to us: silence, as on a real bus
        if inst == Instruction.READ:
            if len(params) != 4:
                self.status(servo, StatusError.DATA_LENGTH)
                return
            addr, size = struct.unpack("<HH", params)
            if addr + size > len(servo.table):
                self.status(servo, StatusError.ACCESS)
                return
            self.status(servo, StatusError.NONE, servo.read(addr, size))
        elif inst == Instruction.WRITE:
            if len(params) < 3:
                self.status(servo, StatusError.DATA_LENGTH)
                return
            addr = struct.unpack("<H", params[:2])[0]
            self.status(servo, servo.write(addr, params[2:]))
        else:
            self.status(servo, StatusError.INSTRUCTION)
