#!/usr/bin/env python3
"""Generate the shared codec vectors tests/vectors/codec_vectors.{json,h} from dbc/frac.dbc.

Each vector is one frame: physical input values, the raw integers cantools' rounding
gives (then saturated to the bit range, see frac.can_contract), the alive counter,
the CRC and the payload bytes (8, or 16 for TesterCmd and EcuStatus), all produced by :mod:`frac.can_contract` on top of
cantools. The cases cover zero, typical values, the declared range edges, exact
half-LSB ties (cantools rounds half to even), the raw bit limits and out-of-range
inputs that saturate.

The JSON file is for Python tests and humans; the C header carries the same data for
the cmocka test tests/c/test_codec.c, which unpacks the bytes of every frame the ECU
receives and checks the raw integers, and packs + seals the raw values of every frame
the ECU sends and compares the bytes. Direction is the ECU's view: "rx" (ECU unpacks)
or "tx" (ECU packs).

Usage::

    python -m frac.codegen.codec_vectors           # (re)write the two files
    python -m frac.codegen.codec_vectors --check   # exit 1 if they differ from a fresh generation
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from frac import can_contract as cc
from frac.corners import CORNERS
from frac.crc8 import CRC8H2F_CHECK, CRC8H2F_INIT, CRC8H2F_POLY, CRC8H2F_XOR_OUT

ROOT = Path(__file__).resolve().parents[3]  # host/frac/codegen/ -> repository root
DBC = ROOT / "dbc" / "frac.dbc"
JSON_PATH = ROOT / "tests" / "vectors" / "codec_vectors.json"
HEADER_PATH = ROOT / "tests" / "vectors" / "codec_vectors.h"
GENERATOR = "python -m frac.codegen.codec_vectors"
MAX_SIGNALS = 40
MAX_BYTES = 16

# (id, message, counter, physical values without Crc/Counter, note)
Case = tuple[str, str, int, dict[str, float], str]


def _sensor(d: float, r: float, v: float, fault: int = 0) -> dict[str, float]:
    return {"SensorFault": fault, "Deflection": d, "DeflectionRate": r, "Velocity": v}


def _corners(prefix: str, values: tuple[float, float, float, float]) -> dict[str, float]:
    return {f"{prefix}{c}": x for c, x in zip(CORNERS, values, strict=True)}


def _status(mode: int, faults: str, sats: str, cycle: int, extra: int = 0) -> dict[str, float]:
    """EcuStatus values; ``extra`` (0..15) varies every field added for issue 10 from one seed."""
    values: dict[str, float] = {
        "Mode": mode, "CycleCounter": cycle, "Masquerade": extra & 1, "DevelopmentKey": (extra >> 1) & 1,
        "ModeReason": (extra >> 2) & 1, "AdaptationReset": (extra >> 3) & 1, "TesterVerdict": extra % 13,
        "FreshnessLatest": (0x123457 * extra) & 0xFFFFFF, "TesterLockout": (extra >> 1) & 1,
        "KeyMissing": (extra >> 2) & 1,
    }  # fmt: skip
    for i, (c, f, s) in enumerate(zip(CORNERS, faults, sats, strict=True)):
        values[f"CornerFault{c}"] = int(f)
        values[f"ForceSat{c}"] = int(s)
        values[f"E2eStatus{c}"] = (extra + i) % 6
        values[f"Degrade{c}"] = (extra + 2 * i) % 9
        values[f"Ramp{c}"] = (extra >> i) & 1
    return values


def _tester(mode: int, reset: int, freshness: int, mac: int) -> dict[str, float]:
    """TesterCmd values with explicit SecOC fields (codec vectors: the MAC need not verify)."""
    return {"ModeRequest": mode, "ResetAdaptation": reset, "Freshness": freshness, "Mac": mac}


def cases() -> list[Case]:
    """The vector cases, in file order."""
    out: list[Case] = [
        ("sensor_fl_zero", "SensorFL", 0, _sensor(0.0, 0.0, 0.0), "all zero"),
        ("sensor_fl_typical", "SensorFL", 7, _sensor(0.0123456, -0.98765, 1.2345), "typical values"),
        ("sensor_fl_declared_max", "SensorFL", 15, _sensor(0.16, 2.5, 2.5), "declared maxima, counter 15"),
        ("sensor_fl_declared_min", "SensorFL", 1, _sensor(-0.16, -2.5, -2.5), "declared minima"),
        ("sensor_fl_half_lsb_a", "SensorFL", 2, _sensor(2.5e-6, 5e-5, 0.00025),
         "exact ties 0.5, 0.5, 2.5 LSB -> 0, 0, 2 (half to even)"),
        ("sensor_fl_half_lsb_b", "SensorFL", 3, _sensor(-7.5e-6, 0.00015, -0.00025),
         "ties -1.5 -> -2, -2.5 -> -2; 0.00015/1e-4 = 1.4999999999999998 in double -> 1"),
        ("sensor_fl_raw_limits_a", "SensorFL", 4, _sensor(0.163835, -3.2768, 3.2767),
         "raw 32767 / -32768 / 32767: representable, outside the declared range"),
        ("sensor_fl_raw_limits_b", "SensorFL", 8, _sensor(-0.16384, 3.2767, -3.2768),
         "raw -32768 / 32767 / -32768: representable, outside the declared range"),
        ("sensor_fl_saturated", "SensorFL", 5, _sensor(0.2, -3.0, 9.9), "beyond the bits: saturated"),
        ("sensor_fl_fault", "SensorFL", 6, _sensor(0.0, 0.0, 0.0, fault=1), "SensorFault set"),
    ]
    for corner in ("FR", "RL", "RR"):
        out.append((f"sensor_{corner.lower()}_typical", f"Sensor{corner}", 7, _sensor(0.0123456, -0.98765, 1.2345),
                    "same values as sensor_fl_typical: only the data ID (CAN ID) changes the CRC"))
    out += [
        ("actuator_zero", "ActuatorCmd", 0, _corners("Force", (0.0, 0.0, 0.0, 0.0)), "all zero"),
        ("actuator_typical", "ActuatorCmd", 9, _corners("Force", (123.4, -567.8, 1000.5, -1000.5)),
         "typical; 1000.5 -> 1000 and -1000.5 -> -1000 (half to even)"),
        ("actuator_half_lsb", "ActuatorCmd", 10, _corners("Force", (0.5, 1.5, -0.5, -1.5)), "ties -> 0, 2, 0, -2"),
        ("actuator_limits", "ActuatorCmd", 11, _corners("Force", (4000.0, -4000.0, 4095.0, -4096.0)),
         "declared +-4000 N, raw limits 4095 / -4096"),
        ("actuator_saturated", "ActuatorCmd", 15, _corners("Force", (5000.0, -5000.0, 1e6, -1e6)),
         "beyond the bits: saturated, counter 15"),
        ("status_passive", "EcuStatus", 0, _status(0, "0000", "0000", 0), "passive, no flags"),
        ("status_constant_gains", "EcuStatus", 1, _status(1, "1010", "0101", 123456789, 5),
         "constant gains, alternating flags"),
        ("status_fuzzy", "EcuStatus", 15, _status(2, "1111", "1111", 0xFFFFFFFF, 15), "fuzzy, all flags, max cycle"),
        ("status_mixed", "EcuStatus", 7, _status(2, "0110", "1000", 4242, 10), "every issue-10 field non-zero"),
        ("rho_hat_a", "EcuRhoHat", 0, _corners("RhoHat", (0.0, 25.0, 12.3456, 0.0025)),
         "0, rho_hat_max, typical, tie 0.5 LSB -> 0"),
        ("rho_hat_b", "EcuRhoHat", 1, _corners("RhoHat", (0.0075, 40.955, 41.0, 7.5)),
         "tie 1.5 -> 2, raw max 8191 (out of range), saturated, typical"),
        ("rho_hat_d_a", "EcuRhoHatD", 2, _corners("RhoHatD", (0.0, 80.0, 40.25, 0.005)),
         "0, declared max, B1*4 m/s + 0.25, tie 0.5 LSB -> 0"),
        ("rho_hat_d_b", "EcuRhoHatD", 3, _corners("RhoHatD", (0.015, 81.91, 100.0, 0.25)),
         "tie 1.5 -> 2, raw max 8191 (out of range), saturated, rho_hat_d2 max"),
        ("tester_passive", "TesterCmd", 0, _tester(0, 0, 1, 0x0102030405), "request passive"),
        ("tester_fuzzy_reset", "TesterCmd", 1, _tester(2, 1, 0xABCDEF, 0xFFFFFFFFFF), "fuzzy + reset, field maxima"),
        ("tester_keep_reset", "TesterCmd", 14, _tester(3, 1, 0xFFFFFF, 0), "keep mode, reset only"),
        ("tester_constant_gains", "TesterCmd", 15, _tester(1, 0, 0x800000, 0x8000000001),
         "constant gains, counter 15"),
        ("test_clock_zero", "TestClock", 0, {"TimeUs": 0}, "virtual clock at 0 (test only)"),
        ("test_clock_max", "TestClock", 9, {"TimeUs": 0xFFFFFFFF}, "virtual clock at 2^32 - 1 us"),
    ]
    return out


def build(dbc: Path = DBC) -> dict[str, Any]:
    """The vector document (JSON-ready)."""
    db = cc.load_database(dbc)
    vectors = []
    for vid, name, counter, values, note in cases():
        message = db.get_message_by_name(name)
        frame = cc.encode_frame(name, values, counter, dbc_path=dbc)
        raw = cc.decode_frame(name, frame.data, dbc_path=dbc).raw
        vectors.append({
            "id": vid,
            "message": name,
            "frame_id": message.frame_id,
            "direction": "tx" if message.senders == ["ECU"] else "rx",
            "counter": counter,
            "physical": values,
            "raw": {s.name: raw[s.name] for s in message.signals},
            "data": frame.data.hex(),
            "out_of_range": list(frame.out_of_range),
            "saturated": list(frame.saturated),
            "note": note,
        })
    return {
        "generator": GENERATOR,
        "source": "dbc/frac.dbc",
        "rounding": "raw = round((physical - offset) / factor) in double, round half to even "
                    "(cantools numeric_scaled_to_raw), then saturated to the signal's bit range",
        "crc": {"name": "CRC8H2F", "poly": CRC8H2F_POLY, "init": CRC8H2F_INIT, "xor_out": CRC8H2F_XOR_OUT,
                "reflected": False, "check_input": "123456789", "check": CRC8H2F_CHECK,
                "covers": "[frame_id & 0xFF, frame_id >> 8, data[1..n-1]]; stored in data[0]"},
        "vectors": vectors,
    }


def render_json(doc: dict[str, Any]) -> str:
    return json.dumps(doc, indent=1) + "\n"


def render_header(doc: dict[str, Any]) -> str:
    """The same vectors as C initialisers (raw values in DBC signal order, with names)."""
    lines = [
        f"/* Generated by {GENERATOR} from dbc/frac.dbc (same data as codec_vectors.json). Do not edit. */",
        "#ifndef FRAC_CODEC_VECTORS_H",
        "#define FRAC_CODEC_VECTORS_H",
        "",
        "#include <stddef.h>",
        "#include <stdint.h>",
        "",
        f"#define FRAC_VEC_MAX_SIGNALS {MAX_SIGNALS}u",
        f"#define FRAC_VEC_MAX_BYTES {MAX_BYTES}u",
        f"#define FRAC_VEC_CRC_CHECK 0x{doc['crc']['check']:02X}u /* CRC8H2F(\"123456789\") */",
        "",
        "typedef struct {",
        "    const char *id;",
        "    const char *message;",
        "    uint32_t frame_id;",
        "    int tx; /* 1: the ECU packs this frame, 0: the ECU unpacks it */",
        "    size_t len; /* payload bytes */",
        "    uint8_t data[FRAC_VEC_MAX_BYTES];",
        "    size_t n_signals;",
        "    const char *names[FRAC_VEC_MAX_SIGNALS];",
        "    int64_t raw[FRAC_VEC_MAX_SIGNALS];",
        "} frac_codec_vector;",
        "",
        "static const frac_codec_vector k_codec_vectors[] = {",
    ]
    for v in doc["vectors"]:
        data = bytes.fromhex(v["data"])
        if len(v["raw"]) > MAX_SIGNALS:
            raise ValueError(f"{v['id']}: more than {MAX_SIGNALS} signals")
        names = ", ".join(f'"{n}"' for n in v["raw"])
        raws = ", ".join(f"INT64_C({x})" for x in v["raw"].values())
        lines += [
            f"    {{ \"{v['id']}\", \"{v['message']}\", 0x{v['frame_id']:03X}u, {1 if v['direction'] == 'tx' else 0},",
            f"      {len(data)}u, {{ " + ", ".join(f"0x{b:02X}u" for b in data) + " },",
            f"      {len(v['raw'])}u, {{ {names} }},",
            f"      {{ {raws} }} }},",
        ]
    lines += [
        "};",
        "",
        "#define FRAC_VEC_COUNT (sizeof k_codec_vectors / sizeof k_codec_vectors[0])",
        "",
        "#endif /* FRAC_CODEC_VECTORS_H */",
        "",
    ]
    return "\n".join(lines)


def outputs(dbc: Path = DBC) -> dict[Path, str]:
    doc = build(dbc)
    return {JSON_PATH: render_json(doc), HEADER_PATH: render_header(doc)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if the committed vector files are out of date")
    args = parser.parse_args(argv)
    stale = []
    for path, text in outputs().items():
        if args.check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(str(path.relative_to(ROOT)))
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path.relative_to(ROOT)}")
    if stale:
        print(f"out of date with dbc/frac.dbc: {', '.join(stale)}; run {GENERATOR}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
