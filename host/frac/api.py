"""The notebook facade: FRAC in a few calls, results as pandas DataFrames, plots as matplotlib Figures.

>>> import frac
>>> cal = frac.load_calibration()                       # the packaged default.toml, or a path
>>> road = frac.make_road("bump", cal, height_m=0.05)   # 'frac roads' lists roads and options
>>> run = frac.run("frac", road, duration_s=1.0, calibration=cal)
>>> df = run.to_dataframe()                             # index t_s; bounce_m, ..., force_applied_n_FL, ...
>>> fig = run.figure()                                  # matplotlib Figure (display it, or fig.savefig)
>>> frac.metrics_dataframe([run, frac.run("passive", road, 1.0, calibration=cal)])
>>> fr = frac.frequency_response("frac", "heave", f_min_hz=1, f_max_hz=10, per_octave=2, calibration=cal)
>>> frac.frf_dataframe(fr)                              # index frequency_hz; gain/gain_db/phase_deg per output

The names are ``run`` and ``frequency_response``, not ``simulate`` and ``frf``: those are the
modules ``frac.simulate`` and ``frac.frf``, which a package attribute cannot also be.

Nothing here touches matplotlib's global state: figures are drawn on their own Agg canvas
(:mod:`frac.report.canvas`), never through pyplot, so a notebook's backend stays as it is. Files of the
``frac`` command read back with :func:`read_time_series`; their layouts are in docs/results.md.
pandas is optional for the package (``pip install 'frac[notebook]'``) and needed only for DataFrames.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from frac.calibration import Calibration
from frac.calibration import load_calibration as _load_calibration
from frac.corners import CORNERS

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from frac.frf.closed_loop import FrequencyResponse
    from frac.road import Road
    from frac.simulate import SimulationResult


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        raise ImportError("frac's DataFrames need pandas: pip install 'frac[notebook]' (or pandas)") from None
    return pandas


def load_calibration(path: str | Path | None = None) -> Calibration:
    """The calibration file at ``path`` (vehicle, timing, gains), or the packaged default."""
    return _load_calibration(path)


def _cal(calibration: Calibration | str | Path | None) -> Calibration:
    return calibration if isinstance(calibration, Calibration) else load_calibration(calibration)


def make_road(name: str, calibration: Calibration | str | Path | None = None, **options: Any) -> Road:
    """Road ``name`` (ramp, bump, pothole, left-bump, iso8608, sine, chirp) for the calibration's car."""
    from frac.road import make_road as _make_road

    return _make_road(name, _cal(calibration).vehicle, **options)


def _columns(signals: dict[str, np.ndarray], car: int) -> dict[str, np.ndarray]:
    cols: dict[str, np.ndarray] = {}
    for name, arr in signals.items():
        a = arr[:, car]
        if a.ndim == 1:
            cols[name] = a
        else:
            for j, corner in enumerate(CORNERS):
                cols[f"{name}_{corner}"] = a[:, j]
    return cols


@dataclass
class Run:
    """One simulated run: the :class:`~frac.simulate.SimulationResult` plus DataFrame and Figure views."""

    result: SimulationResult

    @property
    def controller(self) -> str:
        return self.result.controller

    def metrics(self, car: int = 0) -> dict[str, float]:
        """Ride and handling figures (docs/metrics.md)."""
        return self.result.metrics(car)

    def to_dataframe(self, car: int = 0) -> pd.DataFrame:
        """Time series of car ``car``: index ``t_s``, a column per signal (``<signal>_<corner>`` for corners)."""
        pd = _pandas()
        return pd.DataFrame(_columns(self.result.signals, car), index=pd.Index(self.result.t_s, name="t_s"))

    def figure(self, car: int = 0) -> Figure:
        """Bounce, pitch, roll and their accelerations (figures 6-8 of the paper) as a Figure."""
        from frac.report import body_figure

        return body_figure([self.result], car)


def run(
    controller: str, road: Road | str = "ramp", duration_s: float | None = None, *,
    calibration: Calibration | str | Path | None = None, **road_options: Any,
) -> Run:  # fmt: skip
    """Run ``controller`` (passive, flc, pid, frac, frac-fixed, ...) over ``road`` for ``duration_s`` seconds.

    ``road`` is a :class:`~frac.road.Road` or a road name (then ``road_options`` build it); without
    ``duration_s`` the road's recommended duration is used.
    """
    from frac.simulate import simulate as _simulate

    cal = _cal(calibration)
    r = road if not isinstance(road, str) else make_road(road, cal, **road_options)
    return Run(_simulate(cal, controller, r, duration_s if duration_s is not None else r.default_duration_s))


def body_figure(runs: Sequence[Run], car: int = 0) -> Figure:
    """Figures 6-8 for several runs (one line per controller)."""
    from frac.report import body_figure as _body_figure

    return _body_figure([r.result for r in runs], car)


def metrics_dataframe(runs: Iterable[Run], car: int = 0) -> pd.DataFrame:
    """One row per run (index: controller), one column per metric."""
    pd = _pandas()
    rows = {r.controller: r.metrics(car) for r in runs}
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("controller")


def frequency_response(
    controller: str, excitation: str = "heave", *, f_min_hz: float = 0.5, f_max_hz: float = 20.0,
    per_octave: float = 4.0, payload_kg: float = 0.0, calibration: Calibration | str | Path | None = None,
) -> FrequencyResponse:  # fmt: skip
    """Sine-dwell frequency response of ``controller`` to a heave, pitch or roll road input (``frac frf``)."""
    from frac.frf.closed_loop import measure_frequency_responses

    out = measure_frequency_responses(_cal(calibration), controller, [excitation], f_min_hz=f_min_hz,
                                      f_max_hz=f_max_hz, per_octave=per_octave, payloads_kg=[payload_kg],
                                      passes=0)  # fmt: skip
    return out[(excitation, float(payload_kg))]


def frf_dataframe(response: FrequencyResponse) -> pd.DataFrame:
    """Index ``frequency_hz``; columns ``<output>_gain`` (output unit per m of road), ``_gain_db``, ``_phase_deg``."""
    pd = _pandas()
    cols: dict[str, np.ndarray] = {"amplitude_m": response.amplitudes_m}
    for name in response.gains:
        cols[f"{name}_gain"] = response.gains[name]
        cols[f"{name}_gain_db"] = response.gain_db(name)
        if name in response.phases_rad:
            cols[f"{name}_phase_deg"] = response.phase_deg(name)
    return pd.DataFrame(cols, index=pd.Index(response.frequencies_hz, name="frequency_hz"))


def frf_figure(responses: Sequence[FrequencyResponse], labels: Sequence[str] | None = None) -> Figure:
    """Gain and phase of each output over frequency, one curve per response, as a Figure."""
    from frac.frf.closed_loop import EXCITATION_OUTPUTS
    from frac.report.frf_plots import Curve
    from frac.report.frf_plots import frf_figure as _frf_figure

    names = labels if labels is not None else [r.controller for r in responses]
    curves = [Curve.of(n, r) for n, r in zip(names, responses, strict=True)]
    return _frf_figure(curves, list(EXCITATION_OUTPUTS[responses[0].excitation]), columns=2)


def read_time_series(path: str | Path, car: int = 0) -> pd.DataFrame:
    """A ``timeseries_<controller>.npz`` or ``.csv`` of ``frac simulate``/``frac hil`` as a DataFrame.

    NPZ arrays carry a car axis (``(K, N)`` body, ``(K, N, 4)`` corner signals; N = 1 for these
    commands, more for ``frac sweep``): ``car`` picks one, as docs/results.md describes.
    """
    pd = _pandas()
    p = Path(path)
    if p.suffix == ".csv":
        return pd.read_csv(p, index_col="t_s")
    with np.load(p) as z:
        t = z["t_s"]
        signals = {k: z[k] for k in z.files if k != "t_s"}
    return pd.DataFrame(_columns(signals, car), index=pd.Index(t, name="t_s"))


__all__ = [
    "Run",
    "body_figure",
    "frequency_response",
    "frf_dataframe",
    "frf_figure",
    "load_calibration",
    "make_road",
    "metrics_dataframe",
    "read_time_series",
    "run",
]
