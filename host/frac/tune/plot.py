"""The Pareto plot of a tuning run: comfort against the worst corner's tyre load and travel.

Two panels, every axis a ratio to passive (passive at (1, 1)): comfort (the tuner's measure,
lower is better) against the worst corner's RMS dynamic tyre load, and against the worst
corner's RMS travel, over every car and road of the batch. Each stable candidate the search
evaluated is a dot (feasible: coloured; infeasible: grey); the winner a star; the LQR frontier
at the same budgets (:mod:`frac.tune.frontier_ref`, nominal car) a line; the constraint limits
dashed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from frac.report.canvas import new_figure, save_figure
from frac.tune.frontier_ref import FrontierPoint
from frac.tune.problem import Candidate, Constraints


def plot_pareto(path: Path, candidates: Sequence[Candidate], winner: Candidate, constraints: Constraints,
                frontier: Sequence[FrontierPoint], title: str) -> Path:  # fmt: skip
    """Write the figure (module docstring) to ``path``."""
    fig = new_figure((11.0, 4.8))
    axes = fig.subplots(1, 2, sharey=True)
    stable = [c for c in candidates if c.stable and math.isfinite(c.comfort)]
    panels = (("worst_tyre", "worst-corner RMS dynamic tyre load / passive", constraints.tyre_load_rms, "tyre"),
              ("worst_travel", "worst-corner RMS travel / passive", constraints.travel_rms, "travel"))  # fmt: skip
    for ax, (attr, label, limit, sweep) in zip(axes, panels, strict=True):
        for feasible, colour, name in ((False, "0.75", "candidate (infeasible)"), (True, "tab:blue", "candidate")):
            pts = [c for c in stable if c.feasible == feasible]
            if pts:
                ax.plot([getattr(c, attr) for c in pts], [c.comfort for c in pts], ".", ms=3, color=colour,
                        alpha=0.6, label=name)  # fmt: skip
        travel_limit, tyre_limit = constraints.travel_rms or 1.0, constraints.tyre_load_rms or 1.0
        if sweep == "tyre":
            fr = sorted((p for p in frontier if p.feasible and math.isclose(p.travel_scale, travel_limit)),
                        key=lambda p: p.tyre_scale)  # fmt: skip
            xs = [p.tyre_scale for p in fr]
            what = f"travel ≤ {travel_limit:g}×"
        else:
            fr = sorted((p for p in frontier if p.feasible and math.isclose(p.tyre_scale, tyre_limit)),
                        key=lambda p: p.travel_scale)  # fmt: skip
            xs = [p.travel_scale for p in fr]
            what = f"tyre load ≤ {tyre_limit:g}×"
        if fr:
            ax.plot(xs, [p.comfort for p in fr], "-o", color="tab:green", ms=4, label=f"LQR frontier ({what})")
        ax.plot([1.0], [1.0], "k*", ms=11, label="passive")
        if winner.stable:
            ax.plot([getattr(winner, attr)], [winner.comfort], "*", color="tab:red", ms=14, mec="k",
                    label="winner" + ("" if winner.feasible else " (infeasible)"))  # fmt: skip
        if limit is not None:
            ax.axvline(limit, color="tab:red", ls="--", lw=0.8)
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
        x = [getattr(c, attr) for c in stable] + xs + [1.0]
        ax.set_xlim(max(0.0, min(x) - 0.05), min(float(np.percentile(x, 98)) + 0.1, 3.0))
    axes[0].set_ylabel("comfort: mean(RMS heave acc., Wk) / passive")
    axes[0].legend(fontsize=7, loc="upper right")
    save_figure(fig, title, path)
    return path
