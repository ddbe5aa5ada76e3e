"""Bus load of the contract DBC: worst-case frame lengths and the <= 50 % budget."""

from __future__ import annotations

import random
from pathlib import Path

import cantools
import pytest

from frac import busload as bl
from frac import can_contract as cc

DBC_PATH = Path(__file__).resolve().parents[2] / "dbc" / "frac.dbc"
BUDGET = 0.50


@pytest.fixture(scope="module")
def db() -> cantools.database.can.Database:
    return cc.load_database(DBC_PATH)


def _stuff_bits(bits: list[int]) -> int:
    """Number of stuff bits CAN inserts into ``bits`` (after 5 equal bits, stuff bits count)."""
    count, run, last = 0, 0, None
    for bit in bits:
        run = run + 1 if bit == last else 1
        last = bit
        if run == 5:
            count += 1
            last, run = 1 - bit, 1  # the stuff bit starts a new run
    return count


def test_total_load_at_declared_rates_is_within_50_percent_on_a_vehicle_bus(db):
    """The 50 % budget holds on a vehicle bus (no TestClock) with a measurement session at its budgeted rates,
    and on a bench without one; a bench with both is measured (docs/can-contract.md section 5)."""
    loads = bl.bus_loads(db)
    total = bl.total_load(loads)
    # 6 x 6.225 % at 1 kHz (4 sensors, ActuatorCmd, the test bench's TestClock) + 2 x 0.8225 % (16-byte TesterCmd,
    # EcuStatus at 10 ms) + 2 x 0.6225 % (EcuRhoHat, EcuRhoHatD) + XCP: 64-byte request every 10 ms, DTO every 2 ms
    assert total == pytest.approx(0.4024 + 0.1221, abs=5e-4)
    vehicle = [m for m in loads if m.name != "TestClock"]  # a vehicle bus carries no test clock
    assert bl.total_load(vehicle) <= BUDGET
    assert bl.total_load(vehicle) == pytest.approx(0.3402 + 0.1221, abs=5e-4)
    no_xcp = [m for m in loads if m.name not in cc.XCP_MESSAGES]  # the bench without a measurement session
    assert bl.total_load(no_xcp) <= BUDGET
    assert bl.total_load(no_xcp) == pytest.approx(0.4024, abs=5e-4)


def test_declared_timing_is_can_fd_1_mbit_4_mbit_with_brs(db):
    assert bl.timing_from_db(db) == bl.BusTiming(1e6, 4e6)
    assert all(m.is_fd and cc.uses_bit_rate_switch(m) for m in db.messages)


def test_classic_8_byte_frame_is_135_bits_and_27_percent_of_500k_at_1khz():
    bits = bl.classic_frame_bits(8)
    assert bits.total_bits == 135
    assert bits.duration_us(bl.BusTiming(500e3)) / 1000.0 == pytest.approx(0.27)


def test_classic_can_cannot_carry_the_1khz_loop_even_at_1_mbit(db):
    fast = [m for m in bl.bus_loads(db, bl.BusTiming(1e6), force_classic=True)
            if m.period_ms == 1.0 and m.name != "TestClock"]  # fmt: skip
    assert len(fast) == 5
    assert bl.total_load(fast) == pytest.approx(0.675)
    assert bl.total_load(fast) > BUDGET


def test_fd_8_byte_frame_bits_by_phase():
    bits = bl.fd_frame_bits(8)
    # nominal: 17 arbitration + 4 stuff + CRC delim, ACK, ACK delim, EOF 7, IFS 3
    # data: ESI + DLC 4 + 64 data + 17 stuff + stuff count 4 + CRC 17 + 6 fixed stuff
    assert (bits.nominal_bits, bits.data_bits) == (34, 113)
    assert bits.duration_us(bl.BusTiming(1e6, 4e6)) == pytest.approx(62.25)
    assert bits.duration_us(bl.BusTiming(1e6, 4e6), brs=False) == pytest.approx(147.0)
    big = bl.fd_frame_bits(64)
    assert big.data_bits == 5 + 512 + (22 + 512 - 1) // 4 - 4 + 4 + 21 + 7


def test_worst_case_stuffing_formula_is_tight_and_bounds_random_frames():
    for n in (19, 34, 86, 98):
        worst = [1] * 5 + [0, 0, 0, 0, 1, 1, 1, 1] * 20
        assert _stuff_bits(worst[:n]) == (n - 1) // 4
    rng = random.Random(1)
    for _ in range(2000):
        n = rng.choice((34, 98, 86))
        bits = [rng.choice((0, 1)) if rng.random() < 0.3 else 0 for _ in range(n)]
        assert _stuff_bits(bits) <= (n - 1) // 4


@pytest.mark.parametrize("n", [-1, 9])
def test_classic_frame_rejects_bad_length(n):
    with pytest.raises(bl.BusLoadError):
        bl.classic_frame_bits(n)


def test_fd_frame_rejects_non_dlc_length():
    with pytest.raises(bl.BusLoadError, match="not 9"):
        bl.fd_frame_bits(9)


def test_spontaneous_tester_command_is_budgeted_at_its_minimum_gap(db):
    tester = next(m for m in bl.bus_loads(db) if m.name == "TesterCmd")
    assert tester.period_ms == 10.0


def test_16_byte_fd_frame_bits_by_phase():
    bits = bl.fd_frame_bits(16)
    assert (bits.nominal_bits, bits.data_bits) == (34, 5 + 128 + (22 + 128 - 1) // 4 - 4 + 4 + 17 + 6)
    assert bits.duration_us(bl.BusTiming(1e6, 4e6)) == pytest.approx(82.25)


def test_missing_bitrate_attribute_is_an_error():
    text = DBC_PATH.read_text(encoding="utf-8").replace('BA_ "BaudrateCANFD" 4000000;\n', "").replace(
        'BA_DEF_DEF_  "BaudrateCANFD" 4000000;\n', "").replace('BA_DEF_  "BaudrateCANFD" INT 1000000 8000000;\n', "")
    broken = cantools.database.load_string(text, database_format="dbc")
    with pytest.raises(bl.BusLoadError, match="BaudrateCANFD"):
        bl.timing_from_db(broken)


def test_report_has_a_row_per_message_and_the_total(db):
    report = bl.busload_report(DBC_PATH)
    for m in db.messages:
        assert m.name in report
    assert report.splitlines()[-1].split() == ["total", "52.45"]
    assert "FD 1/4 Mbit/s" in report.splitlines()[0]
