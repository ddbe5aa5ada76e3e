"""The frontier plot: heave acceleration against travel and against dynamic tyre load, per corner.

One PNG per road and heave cost. Every axis is relative to passive (frontier points to the
frequency-domain passive figures, measured controllers to the passive run on the same roads
and seeds), so passive sits at (1, 1) and a point's height is 1 − its comfort gain. Top
row: heave acceleration vs RMS travel of each corner, one frontier line per tyre-load scale;
bottom row: vs RMS dynamic tyre load, one line per travel scale. A controller is a filled
marker; the frontier's best design at that controller's own budget is the hollow marker of
the same colour, joined to it by a dotted line (its length is the distance to the frontier).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from frac.frontier.budget import Frontier, FrontierDistance
from frac.frontier.measure import Measurement
from frac.frontier.pareto import ParetoPoint
from frac.report.canvas import colormap, new_figure, save_figure

_TITLES = {"unweighted": "RMS heave acceleration", "wk": "RMS Wk-weighted heave acceleration"}
_SHORT = {"unweighted": "RMS heave acc.", "wk": "RMS Wk heave acc."}


def _heave(m: Measurement, heave_cost: str) -> float:
    return m.heave_acc_wk_rms_m_s2 if heave_cost == "wk" else m.heave_acc_rms_m_s2


def plot_frontier(
    frontier: Frontier,
    pareto: Sequence[ParetoPoint],
    heave_cost: str,
    path: Path,
    *,
    measurements: Mapping[str, Measurement] | None = None,
    passive_measured: Measurement | None = None,
    distances: Mapping[str, FrontierDistance] | None = None,
) -> Path:
    """Write the frontier figure for ``heave_cost`` ("unweighted" or "wk") to ``path``."""
    model = frontier.model
    k = model.n_corners
    fig = new_figure((3.4 * k, 6.8))
    axes = fig.subplots(2, k, sharey=True, squeeze=False)
    ref = frontier.passive_heave(heave_cost)
    p_travel, p_tyre = frontier.passive.travel_rms_m, frontier.passive.tyre_load_rms_ratio
    travel_scales = sorted({p.travel_scale for p in pareto})
    tyre_scales = sorted({p.tyre_scale for p in pareto})
    cmap = colormap("viridis")

    def line(points: Sequence[ParetoPoint], row: int, label: str, colour: object) -> None:
        ok = [p.points[heave_cost] for p in points if p.points[heave_cost].feasible]
        if not ok:
            return
        y = np.array([q.heave_rms_m_s2 / ref for q in ok])
        for i in range(k):
            x = np.array([(q.figures.travel_rms_m if row == 0 else q.figures.tyre_load_rms_ratio)[i] for q in ok])
            x = x / (p_travel[i] if row == 0 else p_tyre[i])
            order = np.argsort(x)
            axes[row, i].plot(x[order], y[order], "-o", ms=3, color=colour, lw=1.2, label=label if i == 0 else None)

    for j, tyre in enumerate(tyre_scales):
        line([p for p in pareto if p.tyre_scale == tyre], 0, f"frontier, tyre load ≤ {tyre:g}× passive",
             cmap(j / max(1, len(tyre_scales) - 1) * 0.8))  # fmt: skip
    for j, travel in enumerate(travel_scales):
        line([p for p in pareto if p.travel_scale == travel], 1, f"frontier, travel ≤ {travel:g}× passive",
             cmap(j / max(1, len(travel_scales) - 1) * 0.8))  # fmt: skip

    colours = colormap("tab10")
    for n, (name, m) in enumerate((measurements or {}).items()):
        if passive_measured is None:
            break
        c = colours(n % 10)
        y = _heave(m, heave_cost) / _heave(passive_measured, heave_cost)
        dist = (distances or {}).get(name)
        best = None if dist is None else dist.points.get(heave_cost)
        ratios = (m.travel_rms_m / passive_measured.travel_rms_m,
                  m.tyre_load_rms_ratio / passive_measured.tyre_load_rms_ratio)  # fmt: skip
        for i in range(k):
            for row in range(2):
                x = ratios[row][i]
                ax = axes[row, i]
                ax.plot([x], [y], "s", color=c, ms=7, label=name if (row == 0 and i == 0) else None)
                if best is not None and best.feasible:
                    yb = best.heave_rms_m_s2 / ref
                    ax.plot([x], [yb], "s", mfc="none", color=c, ms=7)
                    ax.plot([x, x], [y, yb], ":", color=c, lw=1)
    for i, corner in enumerate(model.corners):
        for row, what in enumerate(("RMS travel", "RMS dynamic tyre load")):
            ax = axes[row, i]
            ax.plot([1.0], [1.0], "k*", ms=10, label="passive" if (row == 0 and i == 0) else None)
            ax.set_xlabel(f"{what} {corner} / passive")
            ax.grid(True, alpha=0.3)
        axes[0, i].set_title(corner)
    for row in range(2):
        axes[row, 0].set_ylabel(f"{_SHORT[heave_cost]} / passive")
        handles, labels = axes[row, 0].get_legend_handles_labels()
        frontier_lines = [i for i, lab in enumerate(labels) if lab.startswith("frontier")]
        axes[row, -1].legend([handles[i] for i in frontier_lines], [labels[i] for i in frontier_lines], fontsize=6,
                             loc="upper right")  # fmt: skip
        if row == 0:
            others = [i for i in range(len(labels)) if i not in frontier_lines]
            axes[0, 0].legend([handles[i] for i in others], [labels[i] for i in others], fontsize=6, loc="upper right")
    title = f"LQR frontier, {frontier.spectrum.label()}: {_TITLES[heave_cost]} (pitch, roll ≤ passive)"
    save_figure(fig, title, path)
    return path
