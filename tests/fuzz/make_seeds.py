#!/usr/bin/env python3
"""Seed corpus of tests/fuzz/fuzz_app_rx.c: a few valid frame sequences in its record format.

Usage: make_seeds.py OUT_DIR   (writes seed_*.bin; standard library only)

Record: [op][id lo][id hi][len][dt lo][dt hi][payload]; op bit 6 = seal the CRC in the
harness, bit 7 = poll/tick after the frame, bits 0..5 = frame flags (0x01 FD, 0x02 BRS).
id bit 15 = index into the harness's table of contract IDs (0x110..0x113, 0x200, ...).
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

FD_BRS = 0x03
SEAL = 0x40
POLL = 0x80
SENSOR = (0x110, 0x111, 0x112, 0x113)
TESTER = 0x200


def record(
    can_id: int,
    payload: bytes,
    dt_us: int,
    *,
    flags: int = FD_BRS,
    seal: bool = True,
    poll: bool = False,
    length: int | None = None,
) -> bytes:
    op = flags | (SEAL if seal else 0) | (POLL if poll else 0)
    n = len(payload) if length is None else length
    return struct.pack("<BHBH", op, can_id & 0x7FFF, n, dt_us) + payload


def sensor(counter: int, d: int, r: int, v: int, fault: bool = False) -> bytes:
    return struct.pack("<BBhhh", 0, (counter & 15) | (0x10 if fault else 0), d, r, v)


def tester(counter: int, mode: int, reset: bool) -> bytes:
    return bytes([0, (counter & 15) | ((mode & 3) << 4) | (0x40 if reset else 0), 0, 0, 0, 0, 0, 0])


def stream(cycles: int, *, drop_fl: range = range(0), tick: bool = False, fault_rr: int = -1) -> bytes:
    out = b""
    counters = [0, 0, 0, 0]
    for k in range(cycles):
        for i, can_id in enumerate(SENSOR):
            if i == 0 and k in drop_fl:
                continue
            d = (k * 733 + i * 2111) % 12000 - 6000
            r = (k * 1237 + i * 977) % 16000 - 8000
            v = (k * 389 + i * 3331) % 10000 - 5000
            dt = 850 if i == 0 else 50
            out += record(
                can_id, sensor(counters[i], d, r, v, fault=(i == 3 and k == fault_rr)), dt, poll=(tick and i == 3)
            )
            counters[i] += 1
    return out


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    seeds = {
        "lockstep_good": b"\x00" + stream(25),
        "timer_good": b"\x01" + stream(25, tick=True),
        "fl_dropout_recovery": b"\x00" + stream(30, drop_fl=range(5, 10)),
        "rr_fault_bit": b"\x00" + stream(20, fault_rr=4),
        "tester": b"\x00"
        + stream(3)
        + record(TESTER, tester(0, 0, False), 100)
        + record(TESTER, tester(1, 1, True), 100)
        + record(TESTER, tester(1, 2, False), 100)
        + record(TESTER, tester(2, 3, True), 100)
        + stream(12),
        "bad_frames": b"\x00"
        + stream(2)
        + record(0x110, sensor(2, 1, 2, 3), 100, seal=False)  # bad CRC
        + record(0x110, sensor(2, 1, 2, 3)[:7], 100)  # len 7
        + record(0x110, sensor(2, 1, 2, 3), 100, flags=0)  # classic CAN
        + record(0x110, b"", 100, flags=0x10, length=0)  # RTR
        + record(0x110, b"", 100, flags=0x20, length=0)  # error frame
        + record(0x123, sensor(0, 0, 0, 0), 100)  # unknown id
        + record(0x110, sensor(2, 32001, 0, 0), 100)  # out of range
        + record(0x111, sensor(2, 0, 0, 0), 5000, poll=True)  # after a timeout
        + stream(4),
    }
    for name, data in seeds.items():
        (out / f"seed_{name}.bin").write_bytes(data)
    print(f"make_seeds: {len(seeds)} seeds in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
