"""The generated A2L (firmware/generated/frac_ecu.a2l): parsed by pya2l, every record as the layout and the DBC say."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pya2l = pytest.importorskip("pya2l")
from pya2l import model  # noqa: E402

from frac.calibration import load_calibration  # noqa: E402
from frac.codegen import REPO_ROOT, a2l, xcp_map  # noqa: E402
from frac.xcp import layout  # noqa: E402
from frac.xcp.frames import xcp_ids  # noqa: E402

A2L = REPO_ROOT / "firmware" / "generated" / a2l.A2L_NAME


@pytest.fixture(scope="module")
def db(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    work = tmp_path_factory.mktemp("a2l")
    copy = work / A2L.name
    shutil.copy(A2L, copy)
    session = pya2l.import_a2l(str(copy), progress_bar=False, loglevel="ERROR")
    yield session
    session.close()


def test_generated_files_are_fresh() -> None:
    cal = load_calibration()
    for path, text in {**a2l.outputs(cal), **xcp_map.outputs()}.items():
        assert path.read_text(encoding="utf-8") == text, f"{path.name} is stale: run python -m frac.codegen"


def test_every_characteristic_as_the_layout(db) -> None:  # type: ignore[no-untyped-def]
    got = {c.name: c for c in db.query(model.Characteristic).all()}
    assert set(got) == {c.name for c in layout.CHARACTERISTICS}
    for c in layout.CHARACTERISTICS:
        rec = got[c.name]
        assert rec.address == c.address, c.name
        assert rec.type == ("CURVE" if c.is_curve else "VAL_BLK" if c.count > 1 else "VALUE")
        assert bool(rec.read_only) == (not c.writable), c.name
        assert rec.lowerLimit == pytest.approx(c.raw_min / 2**c.frac_bits)
        assert rec.upperLimit == pytest.approx(c.raw_max / 2**c.frac_bits)
        cm = db.query(model.CompuMethod).filter(model.CompuMethod.name == rec.conversion).one()
        assert cm.coeffs_linear.a == pytest.approx(2.0**-c.frac_bits)
    force = got["force_limit"]
    assert force.upperLimit == 4000.0  # the DBC's actuator range: no write can command more


def test_every_measurement_as_the_layout(db) -> None:  # type: ignore[no-untyped-def]
    got = {m.name: m for m in db.query(model.Measurement).all()}
    want = {s.name: s for s in layout.signals()}
    assert set(got) == set(want)
    for name, s in want.items():
        m = got[name]
        assert m.ecu_address.address == s.address and m.datatype == s.datatype, name
        cm = db.query(model.CompuMethod).filter(model.CompuMethod.name == m.conversion).one()
        assert cm.coeffs_linear.a == pytest.approx(s.factor), name
    # every measurement lies in the MEAS region of the ECU's map (the slave answers nothing else)
    for s in want.values():
        assert (
            s.address >= layout.MEAS_ADDRESS
            and s.address + layout.TYPES[s.datatype][1] <= layout.MEAS_ADDRESS + layout.MEAS_SIZE
        )


def test_if_data_xcp_names_the_dbc_ids_and_the_transport() -> None:
    text = A2L.read_text(encoding="utf-8")
    request, response = xcp_ids()
    assert f"CAN_ID_MASTER 0x{request:X} CAN_ID_SLAVE 0x{response:X}" in text
    assert "0x0104 2000 2000 0 0 0 0 0 64 64 BYTE_ORDER_MSB_LAST ADDRESS_GRANULARITY_BYTE" in text
    assert '/begin EVENT "control_step" "control_step" 0 DAQ 0xFF 1 6 0xFF /end EVENT' in text
    assert "TIMESTAMP_SUPPORTED 1 SIZE_DWORD UNIT_1US" in text


def test_memory_segments_cover_the_map(db) -> None:  # type: ignore[no-untyped-def]
    segs = {s.name: s for s in db.query(model.MemorySegment).all()}
    for region, name in enumerate(layout.REGION_NAMES):
        assert segs[name].address == layout.region_address(region) and segs[name].size == layout.region_length(region)


def test_a2l_follows_the_calibration(tmp_path: Path) -> None:
    """Another calibration gives another A2L (defaults in the descriptions), so --check catches a stale one."""
    src = (REPO_ROOT / "host" / "frac" / "calibration" / "default.toml").read_text(encoding="utf-8")
    assert "constant_kd_n_s_per_m = 326.5" in src
    other = tmp_path / "other.toml"
    other.write_text(src.replace("constant_kd_n_s_per_m = 326.5", "constant_kd_n_s_per_m = 1300.0"), encoding="utf-8")
    fresh = a2l.outputs(load_calibration(other))[A2L]
    assert fresh != A2L.read_text(encoding="utf-8")
    assert "K_D (constant-gains mode); default 1300" in fresh
