"""Time-domain figures of a comparison run (``frac simulate``, ``frac hil``): body motion and corner signals.

The figures follow the paper's: body bounce/pitch/roll and their accelerations (figures 6-8),
suspension deflections (figure 9), actuator forces (figure 10), tyre loads. Each function
returns a :class:`matplotlib.figure.Figure` (:mod:`frac.report.canvas`: no pyplot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from matplotlib.figure import Figure

from frac.corners import CORNERS
from frac.report.canvas import new_figure, save_figure
from frac.simulate import SimulationResult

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


def body_figure(results: Sequence[SimulationResult], car: int = 0) -> Figure:
    """Figures 6-8: bounce, pitch, roll (left) and their accelerations (right), one line per controller."""
    fig = new_figure((11, 8.5))
    axes = fig.subplots(3, 2, sharex=True)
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


def corner_figure(results: Sequence[SimulationResult], signal: str, scale: float, ylabel: str, car: int = 0) -> Figure:
    """One panel per corner (figures 9 and 10), one line per controller."""
    fig = new_figure((11, 6.5))
    axes = fig.subplots(2, 2, sharex=True, sharey=True)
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
