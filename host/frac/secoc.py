"""The host side of the TesterCmd authentication: AES-128-CMAC MACs in the style of AUTOSAR SecOC.

The same rule as the C library (firmware/include/frac_secoc.h, docs/security.md section 1.2)::

    MAC input = data ID (CAN ID, 4 bytes big endian, bit 31 set for a 29-bit ID)
                || authentic payload || full 64-bit freshness value (big endian)
    MAC       = AES-CMAC_K(MAC input), the frame carries its first ``mac_bits`` bits

computed with the ``cryptography`` package (OpenSSL's CMAC); tests/python/test_ecu_safety.py
checks the tester's frames against the C verifier of the ECU application. :class:`FreshnessCounter`
is the sender's freshness manager: every value used once, strictly increasing, and moved forward
(never back) to the value the ECU publishes in EcuStatus.FreshnessLatest.

:data:`DEVELOPMENT_KEY` is the public development key of firmware/keys/frac_secoc_dev_key.c
(tests and benches only, never in a vehicle); tests/python/test_ecu_safety.py checks it against the
slot linked into the SIL library.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

#: the ASCII bytes "FRAC-DEV-KEY-001": the development key slot's key (firmware/keys/frac_secoc_dev_key.c)
DEVELOPMENT_KEY = b"FRAC-DEV-KEY-001"
DATA_ID_EXTENDED = 0x8000_0000
KEY_BYTES = 16
FRESHNESS_MAX = (1 << 64) - 1


class SecocError(ValueError):
    """Bad input to the SecOC helpers (key length, freshness beyond 2^64-1); one line."""


def data_id(can_id: int, extended: bool = False) -> int:
    """The data ID of a frame: its CAN ID, bit 31 set for a 29-bit identifier (``frac_secoc_data_id``)."""
    return (can_id | DATA_ID_EXTENDED) if extended else can_id


def mac(key: bytes, frame_data_id: int, payload: bytes, freshness: int) -> bytes:
    """The full 16-byte AES-CMAC of (data ID, payload, freshness) under ``key``."""
    if len(key) != KEY_BYTES:
        raise SecocError(f"a SecOC key is {KEY_BYTES} bytes (AES-128), got {len(key)}")
    if not 0 <= freshness <= FRESHNESS_MAX:
        raise SecocError(f"freshness {freshness} outside 0..2^64-1")
    c = CMAC(algorithms.AES(key))
    c.update(struct.pack(">I", frame_data_id) + bytes(payload) + struct.pack(">Q", freshness))
    return c.finalize()


def truncated_tag(full_mac: bytes, mac_bits: int) -> bytes:
    """The first ``mac_bits`` bits of the MAC, most significant first (``ceil(mac_bits / 8)`` bytes, spare bits 0)."""
    n = (mac_bits + 7) // 8
    tag = bytearray(full_mac[:n])
    if mac_bits % 8:
        tag[-1] &= (0xFF << (8 - mac_bits % 8)) & 0xFF
    return bytes(tag)


def reconstruct(latest: int, truncated: int, fv_bits: int) -> int:
    """The full freshness value with low bits ``truncated`` nearest to ``latest`` (``frac_secoc_reconstruct``)."""
    if fv_bits >= 64:
        return truncated
    modulus = 1 << fv_bits
    d = (truncated - latest) % modulus  # forward distance to the next value with these low bits
    if d < modulus >> 1:
        return latest + d if latest <= FRESHNESS_MAX - d else latest - (modulus - d)
    return latest - (modulus - d) if latest >= modulus - d else latest + d


@dataclass
class FreshnessCounter:
    """The sender's freshness: ``take()`` returns a new value each time; ``sync()`` moves it forward only."""

    fv_bits: int
    next_value: int = 1  # a fresh key: the ECU's last accepted value is 0
    used: list[int] = field(default_factory=list, repr=False)

    def take(self) -> int:
        if self.next_value > FRESHNESS_MAX:
            raise SecocError("freshness counter exhausted: a new key is needed")
        value = self.next_value
        self.next_value += 1
        return value

    def sync(self, published_low_bits: int) -> None:
        """Move past the ECU's published last accepted freshness (its ``fv_bits`` low bits), never backwards."""
        latest = reconstruct(self.next_value - 1, published_low_bits, self.fv_bits)
        self.next_value = max(self.next_value, latest + 1)
