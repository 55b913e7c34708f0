"""Dynamixel Protocol 2.0 packets as the emulated servos read and write them: CRC-16, byte
stuffing (FF FF FD -> FF FF FD FD, so the header pattern never appears inside a packet), framing."""

from __future__ import annotations

import enum
import struct

HEADER = b"\xff\xff\xfd\x00"
ALERT = 0x80      # bit 7 of a status packet's error byte: a hardware error is set (read register 70)
BROADCAST = 0xFE  # the id every servo listens to


class Instruction(enum.IntEnum):
    """The instructions the emulated servos answer (and STATUS, the one they send)."""

    PING = 0x01
    READ = 0x02
    WRITE = 0x03
    SYNC_READ = 0x82
    SYNC_WRITE = 0x83
    STATUS = 0x55


class StatusError(enum.IntEnum):
    """Bits 0-6 of a status packet's error byte (bit 7 is ``ALERT``)."""

    NONE = 0
    RESULT_FAIL = 1
    INSTRUCTION = 2
    CRC = 3
    DATA_RANGE = 4
    DATA_LENGTH = 5
    DATA_LIMIT = 6
    ACCESS = 7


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
