"""Distribution plots of a study: a violin and an empirical CDF of each key metric, per controller."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

#: metric -> axis label
KEY_METRICS = {
    "bounce_acc_wk_rms_m_s2": "RMS Wk-weighted heave acc. (m/s²)",
    "tyre_load_rms_ratio_max": "RMS dynamic tyre load / static, worst corner",
    "deflection_peak_m_max": "peak suspension travel, worst corner (m)",
    "force_peak_n_max": "peak actuator force, worst corner (N)",
}


def plot_distributions(table: Any, out_dir: Path, controllers: tuple[str, ...]) -> list[Path]:
    """Write montecarlo_violin.png and montecarlo_cdf.png (atomically, no pyplot); return their paths."""
    from frac.report.canvas import new_figure, save_figure

    metrics = [m for m in KEY_METRICS if m in table.columns]
    paths = []
    for kind in ("violin", "cdf"):
        fig = new_figure((4.2 * len(metrics), 3.8))
        axes = fig.subplots(1, len(metrics), squeeze=False)
        for ax, metric in zip(axes[0], metrics, strict=True):
            data = [table.loc[table["controller"] == c, metric].to_numpy(dtype=float) for c in controllers]
            if kind == "violin":
                ax.violinplot(data, showmedians=True)
                ax.set_xticks(range(1, len(controllers) + 1), controllers, rotation=20)
                ax.set_ylabel(KEY_METRICS[metric])
            else:
                for c, x in zip(controllers, data, strict=True):
                    xs = np.sort(x)
                    ax.step(xs, np.arange(1, xs.size + 1) / xs.size, where="post", label=c)
                ax.set_xlabel(KEY_METRICS[metric])
                ax.set_ylabel("fraction of cars")
                ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
        n_cars = int((table["controller"] == controllers[0]).sum())
        paths.append(save_figure(fig, f"Monte-Carlo: {n_cars} cars per controller", out_dir / f"montecarlo_{kind}.png"))
    return paths
