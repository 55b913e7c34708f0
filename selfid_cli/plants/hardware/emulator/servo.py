"""One emulated XM430: its control table, the checks a real one makes on a write (read-only
registers, EEPROM with torque on, ranges and limits) and its motion toward the goal."""

from __future__ import annotations

import dataclasses

from selfid_cli.plants.hardware.control_tables import XM430, OperatingMode, Torque
from selfid_cli.plants.hardware.emulator.packets import StatusError

_MODES = frozenset(OperatingMode)
# extended and current-based position: goals anywhere in +-256 turns, the position limits do not apply
_UNLIMITED_MODES = (OperatingMode.EXTENDED_POSITION, OperatingMode.CURRENT_BASED_POSITION)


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
        self._w(XM430.reg("operating_mode"), OperatingMode.POSITION)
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
        return self.table[XM430.reg("torque_enable")[0]] == Torque.ON

    @property
    def moving(self) -> bool:
        """Moving (faster than the Moving Threshold) or its motion profile still running."""
        return bool(self._r(XM430.reg("moving")) or self._r(XM430.reg("moving_status")) & 0x02)

    def read(self, addr: int, length: int) -> bytes:
        self.table[XM430.reg("hardware_error_status")[0]] = self.hardware_error
        self._w(XM430.reg("model_number"), self.model_number)
        return bytes(self.table[addr:addr + length])

    READ_ONLY = ("model_number", "firmware_version", "hardware_error_status", "moving", "moving_status",
                 "present_current", "present_velocity", "present_position", "present_input_voltage", "present_temperature")

    def _field(self, name: str, addr: int, data: bytes) -> int | None:
        """The value a write of ``data`` at ``addr`` gives register ``name``, if it covers it."""
        a, size = XM430.reg(name)
        if addr <= a and a + size <= addr + len(data):
            return int.from_bytes(data[a - addr:a - addr + size], "little", signed=True)
        return None

    def write(self, addr: int, data: bytes) -> StatusError:
        """Write ``data`` at ``addr``; returns the status error, as an XM430 would."""
        if addr + len(data) > len(self.table) or not data:
            return StatusError.ACCESS
        end = addr + len(data)
        for a, size in XM430.registers.values():  # a write must not cut a register in two
            if a < addr < a + size or a < end < a + size:
                return StatusError.DATA_LENGTH
        for name in self.READ_ONLY:
            a, size = XM430.reg(name)
            if addr < a + size and a < end:
                return StatusError.ACCESS
        if addr < XM430.eeprom_end and self.torque:
            return StatusError.ACCESS  # EEPROM is writable only with torque off
        mode = self._field("operating_mode", addr, data)
        if mode is not None and mode not in _MODES:
            return StatusError.DATA_RANGE
        cur = self._field("current_limit", addr, data)
        if cur is not None and not 0 <= cur <= 1193:
            return StatusError.DATA_RANGE
        vel = self._field("profile_velocity", addr, data)
        if vel is not None and not 0 <= vel <= self._r(XM430.reg("velocity_limit")):
            return StatusError.DATA_LIMIT
        goal = self._field("goal_position", addr, data)
        if goal is not None:
            if self._r(XM430.reg("operating_mode")) in _UNLIMITED_MODES:
                lo, hi = -1048575, 1048575
            else:
                lo, hi = self._r(XM430.reg("min_position_limit")), self._r(XM430.reg("max_position_limit"))
            if not lo <= goal <= hi:
                return StatusError.DATA_LIMIT
        self.table[addr:addr + len(data)] = data
        if self.hardware_error:  # a servo in shutdown keeps its torque off until rebooted
            self.table[XM430.reg("torque_enable")[0]] = Torque.OFF
        if goal is not None and self.torque and abs(self._target() - self.position) > 0.5:
            # the profile starts with the write, as a real servo's: a read before the emulator's
            # next cycle says so (it said 'in position' and a step could settle before it began)
            self._w(XM430.reg("moving_status"), 0x02)
        return StatusError.NONE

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

    def _target(self) -> float:
        """Where the servo is heading: its goal, or, past contact, where the current reaches its limit."""
        target = float(self._r(XM430.reg("goal_position"), signed=True))
        limit_mA = min(self._r(XM430.reg("current_limit")), self._r(XM430.reg("goal_current"))) * XM430.current_unit_A * 1000
        if self.contact_at is not None and target > self.contact_at:
            # the finger squeezes the object: it stalls where the current reaches the limit
            target = min(target, self.contact_at + limit_mA / self.stiffness_mA_per_tick)
        return target

    def advance(self, dt: float) -> None:
        if self.hardware_error:
            self.table[XM430.reg("torque_enable")[0]] = Torque.OFF
        if not self.torque:
            self._sync_present(0.0, 0.0)
            return
        prof = self._r(XM430.reg("profile_velocity"))
        rpm = min(self.max_rpm, prof * XM430.speed_unit_rpm) if prof else self.max_rpm
        rate = rpm / 60.0 * XM430.ticks_per_rev  # ticks per second
        target = self._target()
        step = max(-rate * dt, min(rate * dt, target - self.position))
        self.position += step
        velocity = step / dt / XM430.ticks_per_rev * 60 / XM430.speed_unit_rpm if dt > 0 else 0.0
        self._sync_present(velocity, self.current_mA(self.position), profile=abs(target - self.position) > 0.5)
