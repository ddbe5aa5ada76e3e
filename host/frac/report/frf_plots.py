"""Frequency-response figures (paper figures 11-15): gain in dB over phase, one column pair per output.

Each output gets a gain panel (dB re 1 output unit per metre of road) with its phase panel
(degrees, the output's lead over the road input; negative = lag) beneath, on a log frequency
axis. Measured points are marked, so the density of the grid is visible; the passive car's
modes (:class:`frac.linear_model.LinearFullCar`) are drawn as dotted verticals.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter

from frac.report.canvas import new_figure, save_figure

#: y-axis words and unit of each output's gain in dB
GAIN_UNITS = {
    "bounce_m": ("bounce / road", "dB re 1 m/m"),
    "bounce_acc_m_s2": ("body acceleration / road", "dB re 1 (m/s²)/m"),
    "pitch_acc_rad_s2": ("pitch acceleration / road", "dB re 1 (rad/s²)/m"),
    "roll_acc_rad_s2": ("roll acceleration / road", "dB re 1 (rad/s²)/m"),
}
for _c in ("FL", "FR", "RL", "RR"):
    GAIN_UNITS[f"dynamic_tyre_force_n_{_c}"] = (f"dynamic tyre load {_c} / road", "dB re 1 N/m")


TICKS_HZ = (0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100)


class Curve:
    """One line of a frequency-response figure: label, frequencies (ascending), gains and phases per output."""

    def __init__(
        self,
        label: str,
        frequencies_hz: np.ndarray,
        gains: Mapping[str, np.ndarray],
        phases_deg: Mapping[str, np.ndarray] | None = None,
        **style: Any,
    ) -> None:
        self.label = label
        self.frequencies_hz = np.asarray(frequencies_hz, dtype=np.float64)
        self.gains = {k: np.asarray(v, dtype=np.float64) for k, v in gains.items()}
        self.phases_deg = {k: np.asarray(v, dtype=np.float64) for k, v in (phases_deg or {}).items()}
        self.style = style

    @classmethod
    def of(cls, label: str, response: Any, **style: Any) -> Curve:
        """From a :class:`frac.frf.closed_loop.FrequencyResponse`."""
        phases = {k: response.phase_deg(k) for k in response.phases_rad}
        return cls(label, response.frequencies_hz, response.gains, phases, **style)


def _db(g: np.ndarray) -> np.ndarray:
    return np.asarray(20.0 * np.log10(np.maximum(g, 1e-300)))


def frf_figure(
    curves: Sequence[Curve],
    outputs: Sequence[str],
    *,
    columns: int = 2,
    modes: Sequence[tuple[str, float]] = (),
    f_range_hz: tuple[float, float] | None = None,
    phase: bool = True,
    panel_titles: Mapping[str, str] | None = None,
) -> Figure:
    """Gain (dB) and phase (deg) of ``outputs``; ``modes`` are (label, Hz) verticals."""
    columns = max(1, min(columns, len(outputs)))
    rows = math.ceil(len(outputs) / columns)
    fig = new_figure((5.6 * columns, (4.1 if phase else 3.0) * rows + 0.5), layout="constrained")
    outer = fig.add_gridspec(rows, columns)
    lo = min(float(c.frequencies_hz.min()) for c in curves) if f_range_hz is None else f_range_hz[0]
    hi = max(float(c.frequencies_hz.max()) for c in curves) if f_range_hz is None else f_range_hz[1]
    for n, out in enumerate(outputs):
        r, col = divmod(n, columns)
        if phase:
            cell = outer[r, col].subgridspec(2, 1, height_ratios=(2.6, 1.0), hspace=0.0)
            ax_g = fig.add_subplot(cell[0])
            ax_p = fig.add_subplot(cell[1], sharex=ax_g)
        else:
            ax_g, ax_p = fig.add_subplot(outer[r, col]), None
        for c in curves:
            if out not in c.gains:
                continue
            style = {"lw": 1.3, "marker": ".", "ms": 3.0, **c.style}
            ax_g.semilogx(c.frequencies_hz, _db(c.gains[out]), label=c.label, **style)
            if ax_p is not None and out in c.phases_deg:
                ax_p.semilogx(c.frequencies_hz, c.phases_deg[out], **style)
        what, unit = GAIN_UNITS.get(out, (out, "dB"))
        ax_g.set_title((panel_titles or {}).get(out, what), fontsize=10)
        ax_g.set_ylabel(f"gain ({unit})", fontsize=8)
        for ax in (ax_g, ax_p):
            if ax is None:
                continue
            ax.set_xlim(lo, hi)
            ax.grid(alpha=0.3, which="both")
            ax.xaxis.set_major_locator(FixedLocator([f for f in TICKS_HZ if lo <= f <= hi]))
            ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
            ax.xaxis.set_minor_formatter(NullFormatter())
            for _label, f in modes:
                ax.axvline(f, color="0.55", ls=":", lw=0.9)
        for label, f in modes:
            ax_g.annotate(
                label,
                (f, 0.0),
                xycoords=("data", "axes fraction"),
                xytext=(2, 3),
                textcoords="offset points",
                fontsize=7,
                color="0.35",
                rotation=90,
                va="bottom",
            )
        if ax_p is not None:
            ax_p.set_ylabel("phase (deg)", fontsize=8)
            ax_g.tick_params(labelbottom=False)
        (ax_p if ax_p is not None else ax_g).set_xlabel("frequency (Hz)", fontsize=9)
        if n == 0:
            ax_g.legend(loc="best", fontsize=7)
    return fig


def mode_markers(modes: Sequence[Any], merge_ratio: float = 1.15) -> list[tuple[str, float]]:
    """(label, Hz) verticals for :meth:`frac.linear_model.LinearFullCar.modes`; modes within ``merge_ratio``
    of the same family (e.g. the four wheel hops) share one line at their mean, labelled with the range."""
    groups: list[list[Any]] = []
    for m in sorted(modes, key=lambda m: m.damped_frequency_hz):
        family = m.name.split(" ")[0] + " " + (m.name.split(" ")[1] if m.name.startswith("wheel") else "")
        last = groups[-1] if groups else None
        if (
            last is not None
            and last[0].name.startswith("wheel")
            and family.startswith("wheel")
            and m.damped_frequency_hz <= merge_ratio * last[0].damped_frequency_hz
        ):
            last.append(m)
        else:
            groups.append([m])
    out = []
    for g in groups:
        f = [m.damped_frequency_hz for m in g]
        if len(g) == 1:
            out.append((f"{g[0].name} {f[0]:.2f} Hz", f[0]))
        else:
            out.append((f"wheel hop {min(f):.1f}-{max(f):.1f} Hz", float(np.mean(f))))
    return out


def plot_frf(
    freqs_hz: np.ndarray,
    gains: Mapping[str, Mapping[str, np.ndarray]],
    labels: Mapping[str, str],
    path: Path,
    title: str,
    phases_deg: Mapping[str, Mapping[str, np.ndarray]] | None = None,
) -> Path:
    """Gain (dB) and, where given, phase curves: one panel pair per output, one line per controller; writes ``path``."""
    curves = [Curve(name, freqs_hz, per_out, (phases_deg or {}).get(name)) for name, per_out in gains.items()]
    fig = frf_figure(curves, list(labels), phase=phases_deg is not None, panel_titles=labels)
    return save_figure(fig, title, path)
