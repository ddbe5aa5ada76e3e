"""CRC-8 known answers, the shared codec vectors, and the generated C codec being current."""

from __future__ import annotations

import importlib
import json
import re
from pathlib import Path
from types import ModuleType

import pytest

from frac import can_contract as cc
from frac.crc8 import CRC8H2F_CHECK, Crc8Error, crc8h2f, frame_crc

ROOT = Path(__file__).resolve().parents[2]
VECTORS = json.loads((ROOT / "tests" / "vectors" / "codec_vectors.json").read_text(encoding="utf-8"))


def _tool(name: str) -> ModuleType:
    return importlib.import_module(f"frac.codegen.{name}")


# ---------------------------------------------------------------- CRC-8


def test_crc8h2f_check_value_of_123456789_is_0xdf():
    assert crc8h2f(b"123456789") == CRC8H2F_CHECK == 0xDF


@pytest.mark.parametrize(
    ("data", "crc"),
    [("00000000", 0x12), ("F20183", 0xC2), ("0FAA0055", 0xC6), ("00FF5511", 0x77),
     ("332255AABBCCDDEEFF", 0x11), ("926B55", 0x33), ("FFFFFFFF", 0x6C)],
)
def test_crc8h2f_autosar_example_table(data, crc):
    assert crc8h2f(bytes.fromhex(data)) == crc


def test_frame_crc_covers_the_data_id_then_bytes_1_to_n_minus_1():
    payload = bytes([0xEE, 1, 2, 3, 4, 5, 6, 7])
    assert frame_crc(0x110, payload) == crc8h2f(bytes([0x10, 0x01, 1, 2, 3, 4, 5, 6, 7]))
    assert frame_crc(0x110, payload) == frame_crc(0x110, bytes([0x00, *payload[1:]]))  # byte 0 ignored
    long = bytes(range(16))  # a 16-byte frame: the CRC covers bytes 1..15 (TesterCmd: freshness and MAC too)
    assert frame_crc(0x200, long) == crc8h2f(bytes([0x00, 0x02, *long[1:]]))
    messages = [m for m in cc.load_database().messages if m.name not in cc.XCP_MESSAGES]  # XCP: no Crc
    crcs = {frame_crc(m.frame_id, payload) for m in messages}
    assert len(crcs) == len(messages) == 10, "every message's data ID must give a distinct CRC for the same payload"


def test_frame_crc_rejects_extended_ids_and_bad_bytes():
    with pytest.raises(Crc8Error):
        frame_crc(0x800, bytes(8))
    with pytest.raises(Crc8Error):
        crc8h2f([1, 256])


# ---------------------------------------------------------------- shared vectors


def test_vector_files_are_current():
    gen = _tool("codec_vectors")
    for path, text in gen.outputs().items():
        assert path.read_text(encoding="utf-8") == text, f"{path.name} stale: run python -m frac.codegen.codec_vectors"


def test_vectors_cover_every_message_ties_edges_and_saturation():
    db = cc.load_database()
    assert {v["message"] for v in VECTORS["vectors"]} == {m.name for m in db.messages} - cc.XCP_MESSAGES
    notes = " ".join(v["note"] for v in VECTORS["vectors"])
    assert "tie" in notes
    assert any(v["saturated"] for v in VECTORS["vectors"])
    assert any(v["out_of_range"] and not v["saturated"] for v in VECTORS["vectors"])
    assert sum(v["direction"] == "tx" for v in VECTORS["vectors"]) >= 10
    assert sum(v["direction"] == "rx" for v in VECTORS["vectors"]) >= 10


@pytest.mark.parametrize("vector", VECTORS["vectors"], ids=lambda v: v["id"])
def test_vector_agrees_with_plain_cantools(vector):
    db = cc.load_database()
    message = db.get_message_by_name(vector["message"])
    data = bytes.fromhex(vector["data"])
    assert message.frame_id == vector["frame_id"] and len(data) == message.length
    raw = message.decode(data, scaling=False, decode_choices=False)
    assert raw == vector["raw"]
    assert frame_crc(message.frame_id, data) == data[0] == vector["raw"]["Crc"]
    assert raw["Counter"] == vector["counter"]
    if not vector["out_of_range"]:
        physical = {**vector["physical"], "Crc": raw["Crc"], "Counter": vector["counter"]}
        assert message.encode(physical, strict=True) == data
    for name, value in vector["physical"].items():
        signal = message.get_signal_by_name(name)
        if name not in vector["saturated"]:
            assert abs(raw[name] * signal.scale + signal.offset - value) <= signal.scale / 2 + 1e-12, name


def test_half_lsb_vectors_round_half_to_even():
    by_id = {v["id"]: v for v in VECTORS["vectors"]}
    assert [by_id["sensor_fl_half_lsb_a"]["raw"][s] for s in ("Deflection", "DeflectionRate", "Velocity")] == [0, 0, 2]
    assert [by_id["actuator_half_lsb"]["raw"][f"Force{c}"] for c in cc.CORNERS] == [0, 2, 0, -2]


# ---------------------------------------------------------------- generated C codec


def test_generated_codec_is_current():
    gen = _tool("codec")
    assert gen.check() == [], "firmware/generated/frac_can.* stale: run python -m frac.codegen.codec"


def test_check_reports_a_stale_or_missing_codec(tmp_path):
    gen = _tool("codec")
    source = ROOT / "firmware" / "generated" / "frac_can.c"
    (tmp_path / "frac_can.c").write_text(source.read_text(encoding="utf-8").replace("0xffu", "0xfeu", 1))
    problems = gen.check(out_dir=tmp_path)
    assert len(problems) == 2
    assert "frac_can.h is missing" in problems[0] and "0xfeu" in problems[1]


@pytest.mark.parametrize("name", ["frac_can.c", "frac_can.h"])
def test_generated_codec_has_no_floating_point_and_names_its_generator(name):
    text = (ROOT / "firmware" / "generated" / name).read_text(encoding="utf-8")
    assert text.splitlines()[0].startswith("/* Generated by python -m frac.codegen.codec from dbc/frac.dbc")
    assert not re.search(r"\b(float|double)\b", text)
    assert not re.search(r"\d{1,2}:\d{2}:\d{2}", text), "timestamp left in generated code"


def test_postprocess_refuses_floating_point():
    gen = _tool("codec")
    text = " * @brief This source file was generated by cantools version 1.0 Mon Jan 1 2026.\nfloat f;\n"
    with pytest.raises(gen.CodecGenerationError, match="floating point left"):
        gen.postprocess(text, "x.c")


def test_reserved_bit_masks_are_the_bits_no_dbc_signal_uses():
    """The generated FRAC_CAN_<MSG>_RESERVED_BITS (what the ECU rejects) against cantools' own layout."""
    header = (ROOT / "firmware" / "generated" / "frac_can.h").read_text(encoding="utf-8")
    db = cc.load_database()
    checked = 0
    for m in db.messages:
        if not any("ECU" in s.receivers for s in m.signals):
            continue
        name = _tool("codec")._c_name(m.name).upper()
        if m.name in cc.XCP_MESSAGES:  # the XCP slave's own rules: no reserved-bit mask, no enforced gap
            assert f"FRAC_CAN_{name}_RESERVED_BITS" not in header and f"FRAC_CAN_{name}_MIN_GAP_MS" not in header
            continue
        used = bytearray(m.length)
        for s in m.signals:
            for bit in cc.signal_bits(s):
                used[bit // 8] |= 1 << (bit % 8)
        found = re.search(rf"#define FRAC_CAN_{name}_RESERVED_BITS {{ (.*) }}", header)
        assert found, m.name
        mask = [int(b.rstrip("u"), 16) for b in found.group(1).split(", ")]
        assert mask == [0xFF ^ b for b in used], m.name
        checked += 1
    assert checked == 6  # 4 sensors, TesterCmd, TestClock
    assert "FRAC_CAN_SENSOR_FL_RESERVED_BITS { 0x00u, 0xE0u," in header  # bits 13..15 of the sensor frames
    assert "#define FRAC_CAN_TESTER_CMD_MIN_GAP_MS (10u)" in header
