"""The line inside the emulator process: the servos on one bus answering the packets it hears
(``Line``), and the layout of the shared memory through which the test's process sees them."""

from __future__ import annotations

import enum
import os
import struct
import termios

from selfid_cli.plants.hardware.control_tables import XM430
from selfid_cli.plants.hardware.emulator.faults import FaultInjector
from selfid_cli.plants.hardware.emulator.packets import (
    ALERT,
    BROADCAST,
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



class Line:
    """The servos on one line: packet handling (inside the emulator process)."""

    def __init__(self, servos: list[EmulatedServo], master: int, slave: int, baud: int, check_baud: bool, log_q,
                 shared, faults: FaultInjector, plans, audit: bool, log_packets: bool):
        self.all = servos
        self.servos: dict[int, EmulatedServo] = {}
        self.twins: dict[int, list[EmulatedServo]] = {}  # ids given to more than one servo
        for s in servos:
            if s.id in self.servos:
                self.twins.setdefault(s.id, [self.servos[s.id]]).append(s)
            else:
                self.servos[s.id] = s
        self.master = master
        self.slave = slave
        self.baud = baud
        self.check_baud = check_baud
        self.log_q = log_q
        self.shared = shared
        self.faults = faults
        self.plans = plans
        self.audit = audit
        self.log_packets = log_packets
        self.request = 0                               # index of the packet being answered
        self.context: tuple[int, int | None] = (0, None)  # its instruction and address (for fault rules)

    def exchange(self, dt: float) -> None:
        """Take the test's settings from shared memory, move the servos by dt (s), publish their
        state, and count the settings as applied -- all in one locked step."""
        shared = self.shared
        with shared.get_lock():
            while self.plans.poll():
                self.faults.set(self.plans.recv())
            for k, s in enumerate(self.all):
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
            counters = len(self.all) * _SLOTS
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
        if self.log_packets:
            self.log_q.put(("tx", data))
        os.write(self.master, data)

    def status(self, servo: EmulatedServo, error: StatusError, params: bytes = b"") -> None:
        alert = ALERT if servo.hardware_error else 0
        self.exchange(0.0)  # what the test reads is up to date before the answer arrives
        data = packet(servo.id, Instruction.STATUS, bytes([error | alert]) + params)
        for twin in self.twins.get(servo.id, [])[1:]:  # the same id twice: both answer at once
            other = packet(twin.id, Instruction.STATUS, bytes([error]) + twin.read(0, len(params)))
            data = bytes(a & b for a, b in zip(data, other)) + data[len(other):] + other[len(data):]
        fault, late_s = self.faults.choose(servo.id, *self.context)
        if self.audit:
            self.log_q.put(("reply", (self.request, servo.id, error | alert, bytes(params), fault)))
        if fault is not None:
            self.log_q.put(("fault", (self.request, servo.id, fault)))
        data = self.faults.apply(fault, late_s, data)
        if data:
            self.send(data)

    def _targets(self, sid: int) -> list[EmulatedServo]:
        """The servos a packet to ``sid`` reaches (all of them for the broadcast id)."""
        if sid == BROADCAST:
            return list(self.all)
        return list(self.twins.get(sid, [self.servos[sid]] if sid in self.servos else []))

    def handle(self, pkt: bytes) -> None:
        sid = pkt[4]
        crc_ok = crc16(pkt[:-2]) == struct.unpack("<H", pkt[-2:])[0]
        body = unstuff(pkt[7:-2])
        servo = self.servos.get(sid)
        inst = body[0] if body else None
        addr = struct.unpack("<H", body[1:3])[0] if inst in (Instruction.READ, Instruction.WRITE,
                                                             Instruction.SYNC_READ) and len(body) >= 3 else None
        self.context = (inst if inst is not None else -1, addr)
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
                for target in self._targets(rest[i]):
                    target.write(addr, rest[i + 1:i + 1 + size])
            return
        if inst == Instruction.WRITE and sid == BROADCAST:  # every servo takes it, none answers
            if len(params) >= 3:
                for target in self.all:
                    target.write(struct.unpack("<H", params[:2])[0], params[2:])
            return
        if inst == Instruction.SYNC_READ and sid == BROADCAST:
            if len(params) < 4:
                return
            addr, size = struct.unpack("<HH", params[:4])
            for i in params[4:]:
                polled = self.servos.get(i)
                if polled is not None:
                    self.status(polled, StatusError.NONE, polled.read(addr, size))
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
            results = [s.write(addr, params[2:]) for s in self._targets(sid)]
            self.status(servo, results[0])
        else:
            self.status(servo, StatusError.INSTRUCTION)
