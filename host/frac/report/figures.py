"""The report's figures, one function per figure, each returning a :class:`matplotlib.figure.Figure`.

Conventions (stated in every caption, docs/report.md): time in s, SI units on every axis with
the scale in the label (mm, deg); bounce positive up, pitch positive nose up, roll positive right
side up (paper Appendix A); deflection ``x_i − y_i`` positive = extension from static; actuator
force positive = pushing the body up and the wheel down; dynamic tyre load positive = more load.
Frequency responses are gain in dB re 1 output unit per metre of road over phase (lead over the
front-left road input). Random roads are shown as spectra and distributions, never as raw time
series.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Future
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter

from frac.corners import CORNERS
from frac.frf.closed_loop import FrequencyResponse
from frac.frontier.budget import BudgetPoint, Frontier, FrontierDistance
from frac.frontier.measure import RoadCase
from frac.report.canvas import new_figure
from frac.report.config import Series
from frac.report.frf_plots import TICKS_HZ, Curve, frf_figure
from frac.report.runs import TRAVEL_BINS_M, TYRE_BINS, RandomRoadSummary
from frac.simulate import SimulationResult

RAD_TO_DEG = 180.0 / math.pi
#: body figures 6-8: degree of freedom -> (displacement signal, scale, label, acceleration signal, label)
BODY_DOF = {
    "bounce": ("bounce_m", 1e3, "bounce (mm)", "bounce_acc_m_s2", "bounce acceleration (m/s²)"),
    "pitch": ("pitch_rad", RAD_TO_DEG, "pitch (deg), + nose up", "pitch_acc_rad_s2", "pitch acceleration (rad/s²)"),
    "roll": ("roll_rad", RAD_TO_DEG, "roll (deg), + right side up", "roll_acc_rad_s2", "roll acceleration (rad/s²)"),
}
#: corner figures 9-10: signal -> (scale, y label)
CORNER_SIGNALS = {
    "deflection_m": (1e3, "deflection x − y (mm), + extension"),
    "force_applied_n": (1.0, "actuator force (N), + body up"),
}
ROAD_COLOUR = "0.6"


def _plot(ax: Axes, t: np.ndarray, y: np.ndarray, s: Series) -> None:
    ax.plot(t, y, label=s.label, lw=1.0 if s.dashed else 1.3, **s.line_style())  # type: ignore[arg-type]


def _road_twin(ax: Axes, t: np.ndarray, z_front: np.ndarray, z_rear: np.ndarray | None) -> Axes:
    """The road input on a right-hand axis in grey (mm): front solid, rear dashed."""
    tw = ax.twinx()
    tw.plot(
        t,
        z_front * 1e3,
        color=ROAD_COLOUR,
        lw=2.2,
        alpha=0.6,
        label="road, front" if z_rear is not None else "road under the wheel",
    )
    if z_rear is not None:
        tw.plot(t, z_rear * 1e3, color=ROAD_COLOUR, lw=2.2, alpha=0.6, ls="--", label="road, rear")
    tw.set_ylabel("road height (mm)", color="0.4", fontsize=8)
    tw.tick_params(axis="y", colors="0.4", labelsize=8)
    ax.set_zorder(tw.get_zorder() + 1)
    ax.patch.set_visible(False)
    return tw


def ramp_body_figure(runs: Mapping[str, SimulationResult], series: Sequence[Series], dof: str) -> Figure:
    """Figures 6-8: one body degree of freedom (left) and its acceleration (right) on the limited ramp."""
    disp, scale, label, acc, label_acc = BODY_DOF[dof]
    fig = new_figure((11.5, 3.9))
    ax_d, ax_a = fig.subplots(1, 2)
    first = runs[series[0].key]
    z = first.signals["road_height_m"][:, 0]
    for s in series:
        r = runs[s.key]
        _plot(ax_d, r.t_s, r.signals[disp][:, 0] * scale, s)
        _plot(ax_a, r.t_s, r.signals[acc][:, 0], s)
    if dof == "bounce":  # same unit: the road on the same axis, so the level change reads directly
        ax_d.plot(first.t_s, z[:, 0] * 1e3, color=ROAD_COLOUR, lw=2.2, alpha=0.6, label="road, front")
        ax_d.plot(first.t_s, z[:, 2] * 1e3, color=ROAD_COLOUR, lw=2.2, alpha=0.6, ls="--", label="road, rear")
        tw = None
    else:
        tw = _road_twin(ax_d, first.t_s, z[:, 0], z[:, 2])
    ax_d.set_ylabel(label)
    ax_a.set_ylabel(label_acc)
    for ax in (ax_d, ax_a):
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ax.set_xlim(first.t_s[0], first.t_s[-1])
    handles, labels = ax_a.get_legend_handles_labels()
    h2, l2 = (tw if tw is not None else ax_d).get_legend_handles_labels()
    road = [(h, lab) for h, lab in zip(h2, l2, strict=True) if lab.startswith("road")]
    ax_a.legend(handles + [h for h, _ in road], labels + [lab for _, lab in road], fontsize=7, loc="upper right")
    return fig


def ramp_corner_figure(runs: Mapping[str, SimulationResult], series: Sequence[Series], signal: str) -> Figure:
    """Figures 9-10: one panel per corner (deflection or actuator force), the road under that wheel in grey."""
    scale, label = CORNER_SIGNALS[signal]
    fig = new_figure((11.5, 6.4))
    axes = fig.subplots(2, 2, sharex=True, sharey=True)
    first = runs[series[0].key]
    twins = []
    for j, (ax, corner) in enumerate(zip(axes.ravel(), CORNERS, strict=True)):
        for s in series:
            r = runs[s.key]
            _plot(ax, r.t_s, r.signals[signal][:, 0, j] * scale, s)
        twins.append(_road_twin(ax, first.t_s, first.signals["road_height_m"][:, 0, j], None))
        ax.set_title(corner, fontsize=10)
        ax.grid(alpha=0.3)
        if j % 2 == 0:
            ax.set_ylabel(label, fontsize=9)
        if j >= 2:
            ax.set_xlabel("time (s)")
    for tw in twins[1:]:
        tw.sharey(twins[0])
    handles, labels = axes[0, 1].get_legend_handles_labels()
    h2, l2 = twins[1].get_legend_handles_labels()
    axes[0, 1].legend(handles + h2, labels + l2, fontsize=7, loc="lower right")
    axes[0, 0].set_xlim(first.t_s[0], first.t_s[-1])
    return fig


def _curves(
    frf: Mapping[str, Mapping[tuple[str, float], FrequencyResponse]],
    series: Sequence[Series],
    excitation: str,
    payload: float = 0.0,
) -> list[Curve]:
    out = []
    for s in series:
        fr = frf.get(s.key, {}).get((excitation, payload))
        if fr is not None:
            out.append(Curve.of(s.label, fr, **s.line_style()))
    return out


def frf_report_figure(
    frf: Mapping[str, Mapping[tuple[str, float], FrequencyResponse]],
    series: Sequence[Series],
    outputs: Sequence[tuple[str, str]],
    modes: Sequence[tuple[str, float]],
    f_range_hz: tuple[float, float],
) -> Figure:
    """Figures 11-14: ``outputs`` as (excitation, output) pairs, gain (dB) over phase, one line per series."""
    curves = []
    for excitation in dict.fromkeys(e for e, _ in outputs):
        curves += _curves(frf, series, excitation)
    return frf_figure(
        curves, [o for _, o in outputs], modes=modes, f_range_hz=f_range_hz, columns=2 if len(outputs) > 1 else 1
    )


def payload_figure(
    frf: Mapping[str, Mapping[tuple[str, float], FrequencyResponse]],
    series: Sequence[Series],
    payloads_kg: Sequence[float],
    nominal_mass_kg: float,
    modes: Sequence[tuple[str, float]],
    f_range_hz: tuple[float, float],
) -> Figure:
    """Figure 15: bounce and body acceleration under sprung-mass variation (heave input); darker = heavier."""
    curves = []
    for s in series:
        for n, p in enumerate(payloads_kg):
            fr = frf.get(s.key, {}).get(("heave", p))
            if fr is None:
                continue
            shade = 0.35 + 0.65 * (n / max(1, len(payloads_kg) - 1))
            style = {**s.line_style(), "alpha": 1.0 - 0.55 * (1 - shade), "lw": 0.9 + 1.0 * shade}
            curves.append(Curve.of(f"{s.label}, M = {nominal_mass_kg + p:g} kg", fr, **style))
    return frf_figure(curves, ["bounce_m", "bounce_acc_m_s2"], modes=modes, f_range_hz=f_range_hz)


def _log_frequency_axis(ax: Axes, lo: float, hi: float) -> None:
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.xaxis.set_major_locator(FixedLocator([f for f in TICKS_HZ if lo <= f <= hi]))
    ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(NullFormatter())


PSD_PANELS = (
    ("wk_heave", "Wk-weighted heave acceleration", "PSD ((m/s²)²/Hz)"),
    ("pitch_acc", "pitch acceleration", "PSD ((rad/s²)²/Hz)"),
    ("roll_acc", "roll acceleration", "PSD ((rad/s²)²/Hz)"),
)


def random_psd_figure(
    random: Mapping[str, Mapping[str, RandomRoadSummary]],
    series: Sequence[Series],
    cases: Sequence[RoadCase],
    f_range_hz: tuple[float, float] = (0.3, 30.0),
) -> Figure:
    """Power spectral densities on the ISO 8608 roads: one row per road, seeds averaged (Welch, Hann)."""
    fig = new_figure((12.5, 3.5 * len(cases) + 0.3))
    axes = np.atleast_2d(fig.subplots(len(cases), 3, squeeze=False))
    for i, case in enumerate(cases):
        for j, (key, title, unit) in enumerate(PSD_PANELS):
            ax = axes[i, j]
            for s in series:
                r = random[s.key][case.key]
                keep = (r.psd_frequency_hz >= f_range_hz[0]) & (r.psd_frequency_hz <= f_range_hz[1])
                ax.plot(r.psd_frequency_hz[keep], r.psd[key][keep], label=s.label, lw=1.1, **s.line_style())  # type: ignore[arg-type]
            ax.set_yscale("log")
            _log_frequency_axis(ax, *f_range_hz)
            ax.set_title(f"{case.label}: {title}", fontsize=9)
            ax.set_ylabel(unit, fontsize=8)
            ax.set_xlabel("frequency (Hz)", fontsize=8)
            ax.grid(alpha=0.3, which="both")
            _clip_log_floor(ax)
    axes[0, 0].legend(fontsize=7, loc="lower left")
    return fig


def _clip_log_floor(ax: Axes, decades: float = 5.0) -> None:
    """Keep the top ``decades`` of a log axis (the ISO band edges drop the spectra to numerical zero)."""
    ys = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()] or [np.ones(1)])
    ys = ys[np.isfinite(ys) & (ys > 0)]
    if ys.size:
        top = float(ys.max()) * 2.0
        ax.set_ylim(max(float(ys.min()) * 0.5, top / 10**decades), top)


def random_distribution_figure(
    random: Mapping[str, Mapping[str, RandomRoadSummary]], series: Sequence[Series], cases: Sequence[RoadCase]
) -> Figure:
    """Probability density of suspension travel and of dynamic tyre load / static load, corners and seeds pooled."""
    fig = new_figure((12.0, 3.4 * len(cases) + 0.3))
    axes = np.atleast_2d(fig.subplots(len(cases), 2, squeeze=False))
    travel_mid = 0.5 * (TRAVEL_BINS_M[1:] + TRAVEL_BINS_M[:-1]) * 1e3
    tyre_mid = 0.5 * (TYRE_BINS[1:] + TYRE_BINS[:-1])
    for i, case in enumerate(cases):
        for j, (mid, attr, xlabel) in enumerate(
            (
                (travel_mid, "travel_density", "suspension travel x − y (mm)"),
                (tyre_mid, "tyre_density", "dynamic tyre load / static load"),
            )
        ):
            ax = axes[i, j]
            densities = []
            for s in series:
                d = getattr(random[s.key][case.key], attr) / (1e3 if j == 0 else 1.0)
                densities.append(d)
                ax.step(mid, np.where(d > 0, d, np.nan), where="mid", label=s.label, lw=1.1, **s.line_style())  # type: ignore[arg-type]
            ax.set_yscale("log")
            peak = max(float(np.max(d)) for d in densities)
            used = np.flatnonzero(np.any(np.array(densities) > peak * 1e-4, axis=0))
            if used.size:
                ax.set_xlim(mid[used[0]], mid[used[-1]])
            ax.set_ylim(peak * 3e-5, peak * 2)
            if j == 1:
                ax.axvline(-1.0, color="tab:red", lw=0.8, ls=":")
                ax.annotate(
                    "lift-off",
                    (-1.0, 0.02),
                    xycoords=("data", "axes fraction"),
                    fontsize=7,
                    color="tab:red",
                    xytext=(3, 0),
                    textcoords="offset points",
                )
            ax.set_xlabel(xlabel, fontsize=8)
            ax.set_ylabel("probability density (1/mm)" if j == 0 else "probability density (1)", fontsize=8)
            ax.set_title(f"{case.label}: {'travel' if j == 0 else 'tyre load'}, 4 corners pooled", fontsize=9)
            ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7, loc="lower center")
    return fig


def _worst(values: np.ndarray, reference: np.ndarray) -> float:
    return float(np.max(np.asarray(values) / np.asarray(reference)))


def tradeoff_map_figure(
    frontiers: Mapping[str, Frontier],
    points: Mapping[tuple[str, str, float, float], Future[BudgetPoint] | BudgetPoint],
    distances: Mapping[str, Mapping[str, FrontierDistance]],
    random: Mapping[str, Mapping[str, RandomRoadSummary]],
    series: Sequence[Series],
    cases: Sequence[RoadCase],
    cost: str,
) -> Figure:
    """Comfort against the worst corner's travel (left) and tyre load (right), relative to passive, per road.

    Lines: the LQR frontier varying one budget with the other at passive's (pitch and roll ≤ passive);
    filled markers: measured series; hollow: the frontier at that series' own budget (dotted: the distance).
    """
    fig = new_figure((12.0, 3.9 * len(cases) + 0.3))
    axes = np.atleast_2d(fig.subplots(len(cases), 2, squeeze=False))
    ylabel = "RMS Wk heave acc. / passive" if cost == "wk" else "RMS heave acc. / passive"
    for i, case in enumerate(cases):
        f = frontiers[case.key]
        ref = f.passive_heave(cost)
        line = {
            k: (p.result() if isinstance(p, Future) else p)
            for k, p in points.items()
            if k[0] == case.key and k[1] == cost
        }
        for j, (vary, what) in enumerate(((2, "travel"), (3, "tyre"))):
            ax = axes[i, j]
            pts = sorted((k[vary], p) for k, p in line.items() if k[5 - vary] == 1.0 and p.feasible)
            if pts:
                xs = [
                    (
                        _worst(p.figures.travel_rms_m, f.passive.travel_rms_m)
                        if what == "travel"
                        else _worst(p.figures.tyre_load_rms_ratio, f.passive.tyre_load_rms_ratio)
                    )
                    for _, p in pts
                ]
                ys = [p.heave_rms_m_s2 / ref for _, p in pts]
                ax.plot(
                    xs,
                    ys,
                    "-o",
                    color="0.45",
                    ms=4,
                    lw=1.4,
                    label=f"LQR frontier ({'travel' if what == 'travel' else 'tyre load'} budget varied)",
                )
            ax.plot([1.0], [1.0], "k*", ms=11, label="passive")
            passive = random["passive"][case.key].measurement
            for s in series:
                if s.key == "passive":
                    continue
                m = random[s.key][case.key].measurement
                x = (
                    _worst(m.travel_rms_m, passive.travel_rms_m)
                    if what == "travel"
                    else _worst(m.tyre_load_rms_ratio, passive.tyre_load_rms_ratio)
                )
                heave = m.heave_acc_wk_rms_m_s2 if cost == "wk" else m.heave_acc_rms_m_s2
                p_heave = passive.heave_acc_wk_rms_m_s2 if cost == "wk" else passive.heave_acc_rms_m_s2
                y = heave / p_heave
                ax.plot([x], [y], "s", color=s.colour, ms=7, label=s.label)
                d = distances.get(s.key, {}).get(case.key)
                best = None if d is None else d.points.get(cost)
                if d is not None and best is not None and best.feasible:
                    yb = best.heave_rms_m_s2 / ref
                    ax.plot([x], [yb], "s", mfc="none", color=s.colour, ms=7)
                    ax.plot([x, x], [y, yb], ":", color=s.colour, lw=1.1)
                    ax.annotate(
                        f"{d.distance_pp[cost]:+.1f} pp",
                        (x, 0.5 * (y + yb)),
                        fontsize=7,
                        color=s.colour,
                        xytext=(4, 0),
                        textcoords="offset points",
                        va="center",
                    )
            ax.set_xlabel(
                f"worst corner RMS {'travel' if what == 'travel' else 'dynamic tyre load'} / passive", fontsize=8
            )
            ax.set_ylabel(ylabel, fontsize=8)
            ax.set_title(case.label, fontsize=9)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="best")
    return fig


def style_map(series: Sequence[Series]) -> dict[str, Any]:
    """Series key -> line style (for tables that colour their rows)."""
    return {s.key: s.line_style() for s in series}
