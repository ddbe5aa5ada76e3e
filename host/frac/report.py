"""Result files and plots: time series (NPZ/CSV), metrics JSON, comparison tables, PNG figures.

Figures follow the paper's: body bounce/pitch/roll and their accelerations (figures 6-8),
suspension deflections (figure 9), actuator forces (figure 10), frequency responses
(figures 11-15).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from frac.corners import CORNERS
from frac.metrics import HEADLINE_KEYS
from frac.results_dir import atomic_output, json_clean, write_json_atomic
from frac.simulate import SimulationResult

TIME_SERIES_FORMATS = ("npz", "csv")


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (PNG files, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, title: str, path: Path) -> Path:
    """Title, tight layout, write ``path`` as PNG and release the figure; returns ``path``."""
    fig.suptitle(title)
    fig.tight_layout()
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        pyplot().close(fig)
    return path


def write_time_series(result: SimulationResult, path: Path, fmt: str = "npz", car: int = 0) -> Path:
    """Write one run's signals (atomically). NPZ keeps every car and signal; CSV one car, a column per signal
    and corner. Arrays streamed to disk during the run (:mod:`frac.resources`) are copied in blocks."""
    if fmt == "npz":
        out = path.with_suffix(".npz")
        arrays: dict[str, np.ndarray] = {"t_s": result.t_s, **result.signals}
        with atomic_output(out) as tmp:
            np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]
        return out
    if fmt != "csv":
        raise ValueError(f"unknown time-series format {fmt!r}; choose from {', '.join(TIME_SERIES_FORMATS)}")
    out = path.with_suffix(".csv")
    series = result.car(car)
    header = ["t_s"]
    columns = [result.t_s]
    for name, arr in series.items():
        if arr.ndim == 1:
            header.append(name)
            columns.append(arr)
        else:
            for j, corner in enumerate(CORNERS):
                header.append(f"{name}_{corner}")
                columns.append(arr[:, j])
    with atomic_output(out) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in zip(*columns, strict=True):
            writer.writerow([f"{v:.9g}" for v in row])
    return out


def write_metrics_json(
    metrics: Mapping[str, Mapping[str, float]],
    path: Path,
    settings: Mapping[str, object],
    *,
    complete: bool = True,
) -> Path:
    """``{"complete": ..., "settings": ..., "controllers": {name: {metric: value}}}``, atomically; NaN as null.

    ``complete`` is False while a run rewrites the file after each controller (and stays False if
    it stops early): the file then holds the controllers finished so far.
    """
    doc = {
        "complete": complete,
        "settings": dict(settings),
        "controllers": {name: dict(m) for name, m in metrics.items()},
    }
    return write_json_atomic(path, json_clean(doc))


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        return "n/a"
    if v == 0:
        return "0"
    if abs(v) >= 1000 or abs(v) < 0.01:
        return f"{v:.3e}"
    return f"{v:.4g}"


def metrics_table(metrics: Mapping[str, Mapping[str, float]], keys: Sequence[str] = HEADLINE_KEYS) -> str:
    """Plain-text table, one row per metric, one column per controller, plus % change vs passive."""
    names = list(metrics)
    base = "passive" if "passive" in metrics else None
    head = ["metric", *names]
    rows = [head]
    for key in keys:
        row = [key]
        for name in names:
            v = float(metrics[name].get(key, float("nan")))
            cell = _fmt(v)
            if base and name != base and key not in ("gap_loss_corners", "chatter_reversals_total"):
                b = float(metrics[base].get(key, float("nan")))
                if math.isfinite(b) and b != 0 and math.isfinite(v):
                    cell += f" ({(v - b) / abs(b) * 100:+.0f}%)"
            row.append(cell)
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def variants_table(metrics: Mapping[str, Mapping[str, float]], keys: Sequence[str]) -> str:
    """Plain-text table with one row per run (e.g. per payload variant) and one column per metric."""
    rows = [["run", *keys]]
    for name, m in metrics.items():
        rows.append([name, *(_fmt(float(m.get(k, float("nan")))) for k in keys)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


#: the time-domain figures of a comparison run: file name -> (signal, scale, y label, title) per corner figure
CORNER_FIGURES = {
    "deflection.png": ("deflection_m", 1e3, "deflection (mm)", "Suspension deflection x − x0"),
    "force.png": ("force_applied_n", 1.0, "force (N)", "Actuator force"),
    "tyre_load.png": ("dynamic_tyre_force_n", 1.0, "force (N)", "Dynamic tyre load"),
}
#: rows of the body figure: (signal, scale, y label) left, the same right (accelerations)
BODY_ROWS = (
    ("bounce_m", 1e3, "bounce (mm)", "bounce_acc_m_s2", 1.0, "bounce acc. (m/s²)"),
    ("pitch_rad", 180 / math.pi, "pitch (deg)", "pitch_acc_rad_s2", 1.0, "pitch acc. (rad/s²)"),
    ("roll_rad", 180 / math.pi, "roll (deg)", "roll_acc_rad_s2", 1.0, "roll acc. (rad/s²)"),
)


def body_figure(results: Sequence[SimulationResult], car: int = 0) -> Any:
    """Figures 6-8: bounce, pitch, roll (left) and their accelerations (right), one line per controller."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    for i, (disp, ks, label, acc, ka, label_a) in enumerate(BODY_ROWS):
        for r in results:
            axes[i, 0].plot(r.t_s, r.signals[disp][:, car] * ks, label=r.controller, lw=1.1)
            axes[i, 1].plot(r.t_s, r.signals[acc][:, car] * ka, label=r.controller, lw=1.1)
        axes[i, 0].set_ylabel(label)
        axes[i, 1].set_ylabel(label_a)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    axes[-1, 1].set_xlabel("time (s)")
    axes[0, 0].legend(loc="best", fontsize=8)
    return fig


def corner_figure(results: Sequence[SimulationResult], signal: str, scale: float, ylabel: str, car: int = 0) -> Any:
    """One panel per corner (figures 9 and 10), one line per controller."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True, sharey=True)
    for j, (ax, corner) in enumerate(zip(axes.ravel(), CORNERS, strict=True)):
        for r in results:
            ax.plot(r.t_s, r.signals[signal][:, car, j] * scale, label=r.controller, lw=1.1)
        ax.set_title(corner, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(loc="best", fontsize=8)
    return fig


def plot_simulation(results: Sequence[SimulationResult], out_dir: Path) -> list[Path]:
    """All time-domain figures of a comparison run (body.png and :data:`CORNER_FIGURES`); returns the files written."""
    written = [save_figure(body_figure(results), f"Body motion, road '{results[0].road}'", out_dir / "body.png")]
    for name, (signal, scale, ylabel, title) in CORNER_FIGURES.items():
        written.append(save_figure(corner_figure(results, signal, scale, ylabel), title, out_dir / name))
    return written


def plot_frf(
    freqs_hz: np.ndarray,
    gains: Mapping[str, Mapping[str, np.ndarray]],
    labels: Mapping[str, str],
    path: Path,
    title: str,
) -> Path:
    """Gain curves: one panel per output, one line per controller (figures 11-15)."""
    plt = pyplot()
    outputs = list(labels)
    ncols = 2
    nrows = math.ceil(len(outputs) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(11, 3.2 * nrows), squeeze=False)
    for ax, out in zip(axes.ravel(), outputs, strict=False):
        for ctrl, per_out in gains.items():
            ax.loglog(freqs_hz, per_out[out], marker=".", lw=1.1, label=ctrl)
        ax.set_title(labels[out], fontsize=10)
        ax.set_xlabel("frequency (Hz)")
        ax.grid(alpha=0.3, which="both")
    for ax in axes.ravel()[len(outputs) :]:
        ax.set_visible(False)
    axes[0, 0].legend(loc="best", fontsize=8)
    return save_figure(fig, title, path)
