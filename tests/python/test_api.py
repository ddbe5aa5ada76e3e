"""The notebook facade: ``import frac`` exposes it, DataFrames have the documented columns, figures leave the
matplotlib backend alone, and docs/examples/notebook_tour.py runs."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import frac
from frac.cli import main as frac_main
from frac.corners import CORNERS

pd = pytest.importorskip("pandas")
ROOT = Path(__file__).resolve().parents[2]


def test_import_frac_exposes_the_facade() -> None:
    for name in ("load_calibration", "make_road", "run", "frequency_response", "metrics_dataframe",
                 "frf_dataframe", "read_time_series", "body_figure", "frf_figure"):  # fmt: skip
        assert name in dir(frac) and callable(getattr(frac, name))
    with pytest.raises(AttributeError):
        _ = frac.no_such_thing  # type: ignore[attr-defined]


def test_run_dataframe_matches_the_result_and_the_npz(tmp_path: Path) -> None:
    run = frac.run("frac", "bump", duration_s=0.5)
    df = run.to_dataframe()
    assert df.index.name == "t_s" and len(df) == 500
    assert {"bounce_m", "pitch_rad", *(f"force_applied_n_{c}" for c in CORNERS)} <= set(df.columns)
    np.testing.assert_array_equal(df["deflection_m_RL"].to_numpy(), run.result.signals["deflection_m"][:, 0, 2])
    assert frac_main(["simulate", "--controller", "frac", "--road", "bump", "--duration", "0.5", "--no-plots",
                      "--quiet", "--out", str(tmp_path)]) == 0  # fmt: skip
    from_file = frac.read_time_series(tmp_path / "timeseries_frac.npz")
    pd.testing.assert_frame_equal(from_file, df, check_like=True)
    m = frac.metrics_dataframe([run])
    assert m.loc["frac", "bounce_peak_m"] == pytest.approx(run.metrics()["bounce_peak_m"])


def test_frequency_response_dataframe_units() -> None:
    fr = frac.frequency_response("passive", "heave", f_min_hz=1.0, f_max_hz=2.0, per_octave=1)
    df = frac.frf_dataframe(fr)
    assert df.index.name == "frequency_hz" and df.index.is_monotonic_increasing
    # bounce per metre of road: ~1 m/m well below the body mode, dB = 20 log10(gain)
    np.testing.assert_allclose(df["bounce_m_gain_db"], 20 * np.log10(df["bounce_m_gain"]))
    assert 0.3 < df["bounce_m_gain"].iloc[0] < 3.0


def test_example_runs_and_keeps_the_backend(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    original = matplotlib.get_backend()
    matplotlib.use("pdf")  # any non-Agg backend a notebook might have
    try:
        before = matplotlib.get_backend()
        monkeypatch.setattr(sys, "argv", ["notebook_tour.py", str(tmp_path)])
        runpy.run_path(str(ROOT / "docs" / "examples" / "notebook_tour.py"), run_name="__main__")
        assert matplotlib.get_backend() == before
    finally:
        matplotlib.use(original)
    for png in ("body.png", "frf.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
