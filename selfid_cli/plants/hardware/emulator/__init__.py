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

Modules: ``packets`` (CRC, stuffing, framing), ``servo`` (one XM430: control table and motion),
``server`` (the process behind the pseudo-terminal, and the test's view of its servos).
"""

from selfid_cli.plants.hardware.emulator.packets import (
    ALERT,
    BROADCAST,
    HEADER,
    Instruction,
    StatusError,
    crc16,
    packet,
    stuff,
    unstuff,
)
from selfid_cli.plants.hardware.emulator.server import Protocol2Emulator, ServoView
from selfid_cli.plants.hardware.emulator.servo import EmulatedServo

__all__ = ["ALERT", "BROADCAST", "HEADER", "EmulatedServo", "Instruction", "Protocol2Emulator", "ServoView",
           "StatusError", "crc16", "packet", "stuff", "unstuff"]
