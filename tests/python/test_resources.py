"""Bounded resources (frac.resources): a run's memory and time are estimated before anything is allocated,
refused beyond the limits in one line, and a recording beyond the memory limit streams to disk unchanged."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest

from frac import cli
from frac.calibration import Calibration
from frac.hil import HilConfig, run_hil
from frac.plant import FullCarPlant
from frac.resources import GIB, Limits, ResourceLimitError, estimate_run, plan
from frac.road import make_road
from frac.simulate import ALL_SIGNALS, RoadWindows, estimate_simulation, road_samples, simulate


def test_a_run_of_1e9_seconds_is_refused_at_once_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    t0 = time.perf_counter()
    rc = cli.main(["simulate", "--duration", "1e9", "--out", str(tmp_path / "o"), "--quiet"])  # was MemoryError
    err = capsys.readouterr().err.strip()
    assert rc == 2 and time.perf_counter() - t0 < 30
    assert err.startswith("frac: error: 4 simulation(s) of 1e+09 s would take about ") and "--max-hours" in err
    assert not (tmp_path / "o").exists(), "a refused run creates no folder"


def test_memory_beyond_the_limit_is_refused_where_nothing_can_stream(calibration: Calibration) -> None:
    road = make_road("ramp", calibration.vehicle)
    with pytest.raises(ResourceLimitError, match=r"needs about .* GB of memory .* more than the limit of 0\.001 GB"):
        simulate(calibration, "passive", road, 60.0, limits=Limits(0.001 * GIB, 3600.0))  # no spill folder: refuse


def test_the_estimate_counts_duration_rate_cars_signals_and_substeps(calibration: Calibration) -> None:
    one = estimate_simulation(calibration, 10.0, 1, 1, ("bounce_m", "deflection_m"), False)
    assert one.n_steps == 10_000 and one.recorded_bytes == 10_000 * (1 + 4) * 8
    batch = estimate_simulation(calibration, 10.0, 8, 8, ("bounce_m", "deflection_m"), True)
    assert batch.recorded_bytes == 8 * 10_000 * (1 + 4 + 40) * 8 and batch.road_bytes > 8 * one.road_bytes / 3
    sub = estimate_run("x", duration_s=10.0, period_s=1e-3, substeps=100, n_cars=1, recorded_per_car_step=0)
    assert sub.road_bytes == (10_000 * 2 * 100 + 1) * 4 * 8 * 3, "road heights at every half sub-step"
    with pytest.raises(ResourceLimitError, match="not a run"):
        estimate_run("x", duration_s=1e300, period_s=1e-3, substeps=1, n_cars=1, recorded_per_car_step=1)


def test_a_recording_beyond_the_memory_limit_streams_to_disk_and_is_bit_identical(
    calibration: Calibration, tmp_path: Path
) -> None:
    road = make_road("iso8608", calibration.vehicle)
    in_ram = simulate(calibration, "frac", road, 1.2, n_cars=2)
    need = estimate_simulation(calibration, 1.2, 2, 1, ALL_SIGNALS, True)
    assert need.recorded_bytes == 2 * 1200 * (6 + 12 * 4 + 40) * 8
    between = Limits(need.streamed_ram_bytes + 0.5 * need.recorded_bytes, 3600.0, spill_dir=tmp_path)
    assert plan(need, between) == "disk"
    assert plan(need, dataclasses.replace(between, spill_dir=None, max_memory_bytes=need.ram_bytes)) == "ram"
    streamed = simulate(calibration, "frac", road, 1.2, n_cars=2, limits=between)
    assert isinstance(streamed.signals["bounce_m"], np.memmap)
    assert len(list(tmp_path.glob("*.npy"))) == len(in_ram.signals) == 18 + 10, "every signal, every diagnostic"
    assert set(streamed.signals) == set(in_ram.signals)
    for name, arr in in_ram.signals.items():
        np.testing.assert_array_equal(streamed.signals[name], arr, err_msg=name)
    assert streamed.metrics(1) == in_ram.metrics(1)


def test_the_road_in_blocks_is_the_road_in_one_piece(calibration: Calibration) -> None:
    plant = FullCarPlant(calibration)
    for road in (make_road("iso8608", calibration.vehicle), make_road("bump", calibration.vehicle, start_m=0.5)):
        whole = road_samples([road], 1000, plant)
        blocks = RoadWindows([road], 1000, plant, block_steps=7)
        for k in (0, 6, 7, 500, 999):
            np.testing.assert_array_equal(blocks.window(k), whole[2 * k : 2 * k + 3])


def test_a_hil_run_streams_to_disk_like_a_simulation(calibration: Calibration, tmp_path: Path) -> None:
    road = make_road("ramp", calibration.vehicle, start_m=0.0)
    in_ram = run_hil(calibration, HilConfig(road=road, duration_s=0.3))
    need = HilConfig(road=road, duration_s=0.3).estimate(calibration)
    cfg = HilConfig(road=road, duration_s=0.3, limits=Limits(need.streamed_ram_bytes + 1000, 3600.0, tmp_path))
    assert cfg.check(calibration) == "disk"
    streamed = run_hil(calibration, cfg)
    assert isinstance(streamed.simulation.signals["force_applied_n"], np.memmap)
    np.testing.assert_array_equal(streamed.forces_raw, in_ram.forces_raw)
    assert np.max(np.abs(in_ram.forces_raw)) > 10
    for name, arr in in_ram.simulation.signals.items():
        np.testing.assert_array_equal(streamed.simulation.signals[name], arr, err_msg=name)


def test_streaming_is_refused_when_the_disk_cannot_hold_it(calibration: Calibration, tmp_path: Path, monkeypatch):
    import shutil

    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10**9, 10**9 - 1000, 1000))  # type: ignore[attr-defined]
    need = estimate_simulation(calibration, 100.0, 1, 1, ALL_SIGNALS, True)
    with pytest.raises(ResourceLimitError, match=r"streaming it to disk needs 0\.07.* GB where 9\.31e-07 GB are free"):
        plan(need, Limits(need.streamed_ram_bytes + 1, 3600.0, tmp_path))


def test_the_limits_come_from_the_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o"
    assert cli.main(["simulate", "--duration", "0.05", "--max-memory-gb", "0", "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == "frac: error: --max-memory-gb must be a number > 0, got 0.0"
    assert cli.main(["simulate", "--duration", "2", "--max-hours", "1e-5", "--out", str(out)]) == 2
    assert "more than the limit of 0.036 s: shorten --duration, or raise --max-hours" in capsys.readouterr().err
    assert not out.exists()
