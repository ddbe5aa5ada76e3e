"""The report's claim arithmetic on small synthetic responses (fast; the full report is in test_report.py)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from frac.report import claims


def _response(f: list[float], gain: list[float]) -> SimpleNamespace:
    return SimpleNamespace(frequencies_hz=np.array(f), gains={"bounce_acc_m_s2": np.array(gain)})


def _data(ref: SimpleNamespace, key: SimpleNamespace) -> SimpleNamespace:
    return SimpleNamespace(frf={"passive": {("heave", 0.0): ref}, "frac": {("heave", 0.0): key}})


def test_excess_over_passive_is_found_inside_the_band_and_at_its_ends() -> None:
    ref = _response([1.0, 4.5, 5.0, 5.5, 10.0], [1.0, 1.0, 1.0, 1.0, 1.0])
    key = _response([1.0, 4.5, 5.0, 5.5, 10.0], [0.5, 1.0, 2.0, 1.0, 0.5])  # +6.02 dB at 5 Hz
    excess, at = claims._max_excess_db(_data(ref, key), "frac", "passive", "heave", "bounce_acc_m_s2", (4.0, 6.0))
    assert at == 5.0 and excess == pytest.approx(20 * np.log10(2.0))


def test_a_grid_with_no_point_inside_the_band_still_gives_the_band_ends() -> None:
    """Found by the coverage work: a coarse grid (no point in 4-6 Hz) made argmax fail on an empty array."""
    ref = _response([1.0, 2.0, 8.0, 16.0], [1.0, 1.0, 1.0, 1.0])
    key = _response([1.0, 2.0, 8.0, 16.0], [1.0, 1.0, 4.0, 4.0])
    excess, at = claims._max_excess_db(_data(ref, key), "frac", "passive", "heave", "bounce_acc_m_s2", (4.0, 6.0))
    # gains interpolated linearly in log f between 2 Hz (x1) and 8 Hz (x4): 6 Hz is the larger end
    assert at == 6.0 and excess == pytest.approx(20 * np.log10(1.0 + 3.0 * np.log(3.0) / np.log(4.0)))
