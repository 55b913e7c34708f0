"""Dynamixel control tables, kept as data: register name -> (address, size in bytes).

From the ROBOTIS e-manual (XM430-W210/W350, MX-28, RX-28) and shared/reference/NOTES.md.
``ticks_per_rev`` and ``max_position`` convert positions; ``stall_current_A`` (Protocol 2.0) or
``torque_limit_max`` (Protocol 1.0) turn the configured force limit into a register value.
Register values with names (Operating Mode, Torque Enable) are IntEnums: they go on the wire as
the plain numbers.
"""

from __future__ import annotations

import dataclasses
import enum


class OperatingMode(enum.IntEnum):
    """XM430 Operating Mode (register 11, EEPROM)."""

    CURRENT = 0
    VELOCITY = 1
    POSITION = 3                  # the factory setting; goals within the position limits
    EXTENDED_POSITION = 4         # multi-turn: the position limits do not apply
    CURRENT_BASED_POSITION = 5    # position control with a current limit: the limits do not apply either
    PWM = 16


class Torque(enum.IntEnum):
    """Torque Enable (XM430 register 64, MX/RX register 24)."""

    OFF = 0
    ON = 1


@dataclasses.dataclass(frozen=True)
class ControlTable:
    name: str
    protocol: float
    model_numbers: dict            # model number -> model name
    ticks_per_rev: float           # encoder ticks per revolution of the horn
    max_position: int              # largest goal position in position mode
    registers: dict                # name -> (address, size)
    eeprom_end: int                # addresses below this are EEPROM (writable only with torque off)
    current_unit_A: float = 0.0    # Protocol 2.0: ampere per unit of Current Limit / Present Current
    stall_current_A: float = 0.0   # Protocol 2.0: stall current at 12 V
    torque_limit_max: int = 0      # Protocol 1.0: Torque Limit full scale
    position_mode: OperatingMode | None = None  # Operating Mode used (Protocol 2.0)
    speed_unit_rpm: float = 0.229  # rev/min per unit of Profile Velocity (XM) or Moving Speed (MX/RX)

    def reg(self, name: str) -> tuple[int, int]:
        try:
            return self.registers[name]
        except KeyError:
            raise KeyError(f"{self.name} has no register {name!r}") from None


XM430 = ControlTable(
    name="XM430", protocol=2.0, model_numbers={1020: "XM430-W350", 1030: "XM430-W210"},
    ticks_per_rev=4096, max_position=4095, eeprom_end=64,
    registers={
        "model_number": (0, 2), "firmware_version": (6, 1), "id": (7, 1), "baud_rate": (8, 1),
        "operating_mode": (11, 1), "current_limit": (38, 2), "velocity_limit": (44, 4), "max_position_limit": (48, 4),
        "min_position_limit": (52, 4), "torque_enable": (64, 1), "hardware_error_status": (70, 1),
        "goal_pwm": (100, 2), "goal_current": (102, 2), "profile_velocity": (112, 4), "goal_position": (116, 4), "moving": (122, 1),
        "moving_status": (123, 1),
        "present_current": (126, 2), "present_velocity": (128, 4), "present_position": (132, 4),
        "present_input_voltage": (144, 2), "present_temperature": (146, 1),
    },
    current_unit_A=0.00269, stall_current_A=2.3, position_mode=OperatingMode.CURRENT_BASED_POSITION,
)

MX28_P1 = ControlTable(
    name="MX-28/RX-28 (Protocol 1.0)", protocol=1.0, model_numbers={29: "MX-28", 28: "RX-28"},
    ticks_per_rev=4096, max_position=4095, eeprom_end=24,
    registers={
        "model_number": (0, 2), "firmware_version": (2, 1), "id": (3, 1), "baud_rate": (4, 1),
        "cw_angle_limit": (6, 2), "ccw_angle_limit": (8, 2), "max_torque": (14, 2),
        "torque_enable": (24, 1), "goal_position": (30, 2), "moving_speed": (32, 2), "torque_limit": (34, 2),
        "present_position": (36, 2), "present_speed": (38, 2), "present_load": (40, 2), "moving": (46, 1),
    },
    torque_limit_max=1023, speed_unit_rpm=0.114,
)

RX28_P1 = dataclasses.replace(MX28_P1, name="RX-28 (Protocol 1.0)", model_numbers={28: "RX-28"},
                              ticks_per_rev=1024 * 360 / 300, max_position=1023, speed_unit_rpm=0.111)

TABLES = {"xm430": XM430, "mx28": MX28_P1, "rx28": RX28_P1}

# Protocol 2.0 Hardware Error Status bits (register 70)
HARDWARE_ERROR_BITS = {0: "input voltage error", 2: "overheating", 3: "motor encoder error",
                       4: "electrical shock", 5: "overload"}
# Protocol 1.0 status-packet error bits
P1_ERROR_BITS = {0: "input voltage error", 1: "angle limit error", 2: "overheating", 3: "range error",
                 4: "checksum error", 5: "overload", 6: "instruction error"}


def decode_bits(value: int, bits: dict) -> list[str]:
    return [name for bit, name in bits.items() if value & (1 << bit)]
