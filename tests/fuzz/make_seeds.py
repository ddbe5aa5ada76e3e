#!/usr/bin/env python3
"""Seed corpus of tests/fuzz/fuzz_app_rx.c: a few valid frame sequences in its record format.

Usage: make_seeds.py OUT_DIR   (writes seed_*.bin; the authenticated TesterCmds need the frac package)

Byte 0: bit 0 = the app has the development key. Record: [op][id lo][id hi][len][dt lo][dt hi][payload];
op bit 6 = seal the CRC in the harness, bit 7 = tick after the frame, bits 0..5 = frame flags (0x01 FD,
0x02 BRS). id bit 15 = index into the harness's table of contract IDs (0x110..0x113, 0x200, ...).
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

FD_BRS = 0x03
SEAL = 0x40
TICK = 0x80
SENSOR = (0x110, 0x111, 0x112, 0x113)
TESTER = 0x200
ACTUATOR = 0x100
WITH_KEY = b"\x01"


def record(
    can_id: int,
    payload: bytes,
    dt_us: int,
    *,
    flags: int = FD_BRS,
    seal: bool = True,
    tick: bool = False,
    length: int | None = None,
) -> bytes:
    op = flags | (SEAL if seal else 0) | (TICK if tick else 0)
    n = len(payload) if length is None else length
    return struct.pack("<BHBH", op, can_id & 0x7FFF, n, dt_us) + payload


def sensor(counter: int, d: int, r: int, v: int, fault: bool = False) -> bytes:
    return struct.pack("<BBhhh", 0, (counter & 15) | (0x10 if fault else 0), d, r, v)


def tester(counter: int, mode: int | None, reset: bool, freshness: int) -> bytes:
    """An authentic TesterCmd (development key); the harness re-seals the same CRC."""
    from frac import can_contract as cc

    return cc.encode_tester_command(None if mode is None else cc.Mode(mode), reset, counter, freshness).data


def stream(cycles: int, *, drop_fl: range = range(0), fault_rr: int = -1, k0: int = 0,
           stuck_rl: bool = False) -> bytes:
    """Plausible sensor sets (0.2 mm per ms, rates consistent), one tick per period (after RR)."""
    out = b""
    for k in range(k0, k0 + cycles):
        for i, can_id in enumerate(SENSOR):
            if i == 0 and k in drop_fl:
                continue
            phase = (k + 37 * i) % 400
            tri = phase if phase < 200 else 400 - phase
            d, r, v = 40 * tri - 4000, 2000 if phase < 200 else -2000, (k * 7 + i * 331) % 2000 - 1000
            if stuck_rl and i == 2:
                d, r, v = 123, 0, 0
            dt = 850 if i == 0 else 50
            out += record(can_id, sensor(k, d, r, v, fault=(i == 3 and k == fault_rr)), dt, tick=(i == 3))
    return out


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    seeds = {
        "good": WITH_KEY + stream(25),
        "no_key_good": b"\x00" + stream(25),
        "fl_dropout_recovery": WITH_KEY + stream(30, drop_fl=range(5, 10)),
        "rr_fault_bit": WITH_KEY + stream(20, fault_rr=4),
        "rl_stuck": WITH_KEY + stream(60, stuck_rl=True),
        "tester": WITH_KEY
        + stream(3)
        + record(TESTER, tester(0, 0, False, 1), 100)
        + record(TESTER, tester(1, 1, True, 2), 7000)
        + record(TESTER, tester(1, 1, True, 2), 7000)  # replay
        + record(TESTER, tester(2, None, True, 4), 7000)
        + record(TESTER, tester(3, 2, False, 5), 10)  # too fast
        + stream(12, k0=3),
        "flood_fl": WITH_KEY
        + stream(3)
        + b"".join(record(0x110, sensor(3 + n, 0, 0, 0), 1) for n in range(40))
        + stream(5, k0=3),
        "attacks": WITH_KEY
        + stream(2)
        + record(ACTUATOR, bytes(8), 100)  # masquerade
        + record(0x110, sensor(2, 32000, 0, 0), 100)  # implausible step (in range)
        + record(0x110, sensor(2, 1, 2, 3), 100, seal=False)  # bad CRC
        + record(0x110, sensor(2, 1, 2, 3)[:7], 100)  # len 7
        + record(0x110, sensor(2, 1, 2, 3), 100, flags=0)  # classic CAN
        + record(0x110, b"", 100, flags=0x10, length=0)  # RTR
        + record(0x110, b"", 100, flags=0x20, length=0)  # error frame
        + record(0x123, sensor(0, 0, 0, 0), 100)  # unknown id
        + record(0x110, sensor(2, 32001, 0, 0), 100)  # out of range
        + record(0x111, bytes([0, 0xE2, 0, 0, 0, 0, 0, 0]), 700)  # reserved bits
        + record(0x111, sensor(2, 0, 0, 0), 5000, tick=True)  # after a timeout
        + stream(4, k0=2),
    }
    for name, data in seeds.items():
        (out / f"seed_{name}.bin").write_bytes(data)
    print(f"make_seeds: {len(seeds)} seeds in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
