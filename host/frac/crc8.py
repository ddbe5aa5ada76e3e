"""CRC-8 of the FRAC CAN contract: AUTOSAR CRC8H2F.

Parameters (Rocksoft model): width 8, polynomial 0x2F, init 0xFF, no input or
output reflection, xor-out 0xFF. Check value CRC("123456789") = 0xDF.

What a frame's CRC covers (the E2E rule, docs/can-contract.md): the data ID
(the 11-bit CAN ID, low byte then high byte) followed by payload bytes 1..7;
byte 0 holds the CRC. A frame with the right layout on the wrong ID fails.

The C twin is ``firmware/src/frac_e2e.c``; both pass the same known answers.
"""

from __future__ import annotations

from collections.abc import Iterable

CRC8H2F_POLY = 0x2F
CRC8H2F_INIT = 0xFF
CRC8H2F_XOR_OUT = 0xFF
CRC8H2F_CHECK = 0xDF  # CRC of b"123456789"


class Crc8Error(ValueError):
    """Input the CRC cannot be computed over (not a sequence of bytes 0..255)."""


def _make_table(poly: int) -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_TABLE = _make_table(CRC8H2F_POLY)


def crc8h2f(data: bytes | bytearray | Iterable[int]) -> int:
    """CRC8H2F of ``data`` (init 0xFF, xor-out 0xFF), an int 0..255."""
    crc = CRC8H2F_INIT
    for byte in data:
        if not 0 <= byte <= 0xFF:
            raise Crc8Error(f"CRC input byte {byte!r} is not in 0..255")
        crc = _TABLE[crc ^ byte]
    return crc ^ CRC8H2F_XOR_OUT


def frame_crc(arbitration_id: int, payload: bytes | bytearray) -> int:
    """The E2E CRC of a FRAC frame: over [id & 0xFF, id >> 8, payload[1:]].

    ``payload`` is the whole frame payload including byte 0 (the CRC slot,
    ignored). ``arbitration_id`` is an 11-bit standard CAN ID.
    """
    if not 0 <= arbitration_id <= 0x7FF:
        raise Crc8Error(f"arbitration ID 0x{arbitration_id:X} is not an 11-bit standard ID")
    if len(payload) < 1:
        raise Crc8Error("payload is empty: byte 0 must hold the CRC")
    return crc8h2f(bytes((arbitration_id & 0xFF, arbitration_id >> 8)) + bytes(payload[1:]))
