"""HIL result files, in the layout of ``frac simulate`` so ``frac compare results/simulate results/hil`` works.

``OUT/metrics.json``               {"settings": ..., "controllers": {"frac-fixed": {metric: value}}}
``OUT/timeseries_frac-fixed.npz``  (or .csv) every plant signal of ``frac simulate`` plus the ECU series
                                   ``ecu_mode``, ``ecu_corner_fault``, ``ecu_force_saturated``,
                                   ``ecu_rho_hat``, ``ecu_rho_hat_d_n`` (last status frame, held per
                                   cycle; NaN before the first) and ``ecu_commands`` (commands per cycle)
``OUT/hil.json``                   counters of the harness, the ECU and the reference ECU, faults,
                                   real-time figures, error (if the run stopped early)
``OUT/*.png``                      the plots of ``frac simulate`` and ``ecu_status.png``
``OUT/bus.log``                    (written during the run by :class:`~frac.hil.bus.BusLog`)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from frac.hil.session import HilResult
from frac.metrics import MetricsError
from frac.report import plot_simulation, write_metrics_json, write_time_series
from frac.results_dir import json_clean, write_json_atomic

#: fewest cycles the ride metrics are computed on (a run stopped earlier has none)
MIN_METRICS_CYCLES = 4


def hil_metrics(result: HilResult) -> dict[str, float]:
    """The ride metrics of ``frac simulate`` for the HIL run ({} if it stopped before MIN_METRICS_CYCLES cycles).

    A run long enough always gets them: the calibration loader has checked the sample rate the
    weighting needs, so a MetricsError here is a real error and propagates.
    """
    if result.completed_cycles < MIN_METRICS_CYCLES:
        return {}
    try:
        return result.simulation.metrics()
    except MetricsError:
        if result.error is not None:  # a run cut short (e.g. non-finite values at the failing cycle)
            return {}
        raise


def ecu_status_figure(result: HilResult) -> Any:
    """Commanded force, fault bits and ρ̂ per corner from the bus: three panels, one line per corner."""
    from frac.corners import CORNERS
    from frac.report import new_figure

    s = result.simulation.signals
    t = result.simulation.t_s
    fig = new_figure((11, 8))
    axes = fig.subplots(3, 1, sharex=True)
    for j, c in enumerate(CORNERS):
        axes[0].plot(t, s["force_commanded_n"][:, 0, j], lw=1.0, label=c)
        axes[1].step(t, s["ecu_corner_fault"][:, 0, j] + 1.2 * j, where="post", lw=1.0, label=c)
        axes[2].plot(t, s["ecu_rho_hat"][:, 0, j], lw=1.0, label=c)
    axes[0].set_ylabel("ActuatorCmd (N)")
    axes[1].set_ylabel("CornerFault (offset per corner)")
    axes[2].set_ylabel("ρ̂ (EcuRhoHat)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8, ncol=4)
    return fig


def plot_ecu_status(result: HilResult, path: Path) -> Path:
    """:func:`ecu_status_figure` written as a PNG."""
    from frac.report import save_figure

    return save_figure(ecu_status_figure(result), f"ECU over the bus, road '{result.simulation.road}'", path)


def write_hil_results(result: HilResult, out_dir: Path, fmt: str = "npz", plots: bool = True) -> list[Path]:
    """Write metrics.json, the time series, hil.json and (``plots``) the PNGs; returns the files written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    name = result.simulation.controller
    written = [
        write_time_series(result.simulation, out_dir / f"timeseries_{name}", fmt),
        write_metrics_json(
            {name: hil_metrics(result)}, out_dir / "metrics.json", {**result.settings, "error": result.error},
            complete=result.error is None,
        ),
        write_json_atomic(out_dir / "hil.json", json_clean(result.summary())),
    ]
    if plots and result.completed_cycles >= 2:
        written += plot_simulation([result.simulation], out_dir)
        written.append(plot_ecu_status(result, out_dir / "ecu_status.png"))
    return written
