"""The eight sections of the report: their figures (with captions naming the paper's figure) and tables.

:data:`FIGURES` lists every figure once — anchor, file stem, how it is drawn from the data, its
caption; :func:`sections` turns the data and the rendered figures into the page's sections, each
with the command that reproduces it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from frac.corners import CORNERS
from frac.frf.closed_loop import FrequencyResponse
from frac.metrics import HEADLINE_KEYS
from frac.report import claims as claims_mod
from frac.report import figures as f
from frac.report.data import ReportData
from frac.report.html import FigureRef, esc, figure, section, table
from frac.report.paper import PAPER_VALUES, calibration_id, same, software_version, value_in

SIGNS = (
    "Signs: bounce + up, pitch + nose up, roll + right side up (paper Appendix A); deflection x − y + = extension "
    "from static; actuator force + = body up, wheel down; dynamic tyre load + = more load."
)
FRF_NOTE = (
    "Gain in dB re 1 output unit per metre of road, phase = lead over the front-left road input; sine dwells "
    "at A(f) = min(A0, v_max/(2πf)), dots = measured frequencies (adaptive grid); dotted verticals: the "
    "passive car's modes (linear model)."
)


@dataclass(frozen=True)
class FigureSpec:
    anchor: str
    stem: str
    draw: Callable[[ReportData], Figure]
    caption: Callable[[ReportData], str]


def _ramp_series(d: ReportData) -> list[f.Series]:
    return [*d.compared, *d.fixed]


def _frf_range(d: ReportData) -> tuple[float, float]:
    return d.cfg.frf_f_range_hz


def _payload_series(d: ReportData) -> list[f.Series]:
    return [d.baselines[0], *d.floats]


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "fig6",
        "fig06_bounce",
        lambda d: f.ramp_body_figure(d.ramp, _ramp_series(d), "bounce"),
        lambda d: (
            "<b>Figure 6 (paper figure 6).</b> Body bounce and its acceleration at the centre of gravity on "
            "the limited ramp (paper figure 5; grey: the road under the front and rear wheels). " + SIGNS
        ),
    ),
    FigureSpec(
        "fig7",
        "fig07_pitch",
        lambda d: f.ramp_body_figure(d.ramp, _ramp_series(d), "pitch"),
        lambda d: "<b>Figure 7 (paper figure 7).</b> Pitch angle and pitch acceleration on the limited ramp. " + SIGNS,
    ),
    FigureSpec(
        "fig8",
        "fig08_roll",
        lambda d: f.ramp_body_figure(d.ramp, _ramp_series(d), "roll"),
        lambda d: (
            "<b>Figure 8 (paper figure 8).</b> Roll angle and roll acceleration on the limited ramp (the "
            "car is asymmetric, c ≠ d, so a ramp on both tracks rolls it). " + SIGNS
        ),
    ),
    FigureSpec(
        "fig9",
        "fig09_deflection",
        lambda d: f.ramp_corner_figure(d.ramp, _ramp_series(d), "deflection_m"),
        lambda d: (
            "<b>Figure 9 (paper figure 9).</b> Suspension deflection per corner on the limited ramp; a "
            "suspension that keeps its working space returns to 0 (grey: the road under that wheel). " + SIGNS
        ),
    ),
    FigureSpec(
        "fig10",
        "fig10_force",
        lambda d: f.ramp_corner_figure(d.ramp, _ramp_series(d), "force_applied_n"),
        lambda d: (
            "<b>Figure 10 (paper figure 10).</b> Actuator force per corner on the limited ramp (limit "
            f"±{d.cals[0].actuator.force_limit_n:g} N; passive is 0). " + SIGNS
        ),
    ),
    FigureSpec(
        "fig11",
        "fig11_heave",
        lambda d: f.frf_report_figure(
            d.frf,
            [d.baselines[0], d.baselines[1], *d.floats],
            [("heave", "bounce_m"), ("heave", "bounce_acc_m_s2")],
            d.modes,
            _frf_range(d),
        ),
        lambda d: (
            "<b>Figure 11 (paper figure 11).</b> Frequency response of body bounce (a) and body acceleration (b) "
            "to a heave road input (all four wheels in phase): passive, FLC, FRAC. " + FRF_NOTE
        ),
    ),
    FigureSpec(
        "fig12",
        "fig12_pitch_roll",
        lambda d: f.frf_report_figure(
            d.frf,
            [d.baselines[0], d.baselines[1], *d.floats],
            [("pitch", "pitch_acc_rad_s2"), ("roll", "roll_acc_rad_s2")],
            d.modes,
            _frf_range(d),
        ),
        lambda d: (
            "<b>Figure 12 (paper figure 12).</b> Frequency response of pitch acceleration (a; front and rear "
            "wheels in anti-phase) and roll acceleration (b; left and right in anti-phase). " + FRF_NOTE
        ),
    ),
    FigureSpec(
        "fig13",
        "fig13_tyre_load",
        lambda d: f.frf_report_figure(
            d.frf,
            [d.baselines[0], d.baselines[1], *d.floats],
            [("heave", f"dynamic_tyre_force_n_{c}") for c in CORNERS],
            d.modes,
            _frf_range(d),
        ),
        lambda d: (
            "<b>Figure 13 (paper figure 13).</b> Frequency response of the dynamic tyre load per corner, heave "
            "input: (a) FL, (b) FR, (c) RL, (d) RR — the road-holding indicator. " + FRF_NOTE
        ),
    ),
    FigureSpec(
        "fig14",
        "fig14_classical",
        lambda d: f.frf_report_figure(
            d.frf,
            [*d.baselines, *d.floats],
            [("heave", "bounce_m"), ("heave", "bounce_acc_m_s2")],
            d.modes,
            _frf_range(d),
        ),
        lambda d: (
            "<b>Figure 14 (paper figure 14).</b> Comparison with the classical controllers FLC and PID: body "
            "bounce (a) and body acceleration (b), heave input. " + FRF_NOTE
        ),
    ),
    FigureSpec(
        "fig15",
        "fig15_mass",
        lambda d: f.payload_figure(
            d.frf, _payload_series(d), d.cfg.payloads_kg, d.cals[0].vehicle.sprung_mass_kg, d.modes, _frf_range(d)
        ),
        lambda d: (
            "<b>Figure 15 (paper figure 15).</b> Body bounce (a) and acceleration (b) for sprung masses "
            + ", ".join(f"{d.cals[0].vehicle.sprung_mass_kg + p:g}" for p in d.cfg.payloads_kg)
            + " kg (payload at the centre of gravity; the controller keeps its nominal parameters); darker and thicker "
            "= heavier. " + FRF_NOTE
        ),
    ),
    FigureSpec(
        "fig-random-psd",
        "fig_random_psd",
        lambda d: f.random_psd_figure(d.random, d.compared, d.cfg.road_cases),
        lambda d: (
            "<b>Random roads: spectra.</b> Power spectral density of the ISO 2631-1 Wk-weighted heave "
            "acceleration at the centre of gravity and of the (unweighted) pitch and roll accelerations, "
            f"{len(d.cfg.random_seeds)} seed(s) × {d.cfg.random_duration_s:g} s averaged (Welch, Hann, "
            f"{d.cfg.psd_resolution_hz:g} Hz resolution). Lower is more comfortable."
        ),
    ),
    FigureSpec(
        "fig-random-dist",
        "fig_random_distribution",
        lambda d: f.random_distribution_figure(d.random, d.compared, d.cfg.road_cases),
        lambda d: (
            "<b>Random roads: distributions.</b> Probability density of the suspension travel x − y "
            "(+ = extension) and of the dynamic tyre load over the static load (−1 = the wheel leaves the ground), "
            "all corners and seeds pooled, log scale to show the tails."
        ),
    ),
    FigureSpec(
        "fig-map",
        "fig_tradeoff_map",
        lambda d: f.tradeoff_map_figure(
            d.frontiers, d.map_points, d.distances, d.random, d.compared, d.cfg.road_cases, d.cfg.map_cost
        ),
        lambda d: (
            "<b>Trade-off map.</b> "
            + ("Wk-weighted" if d.cfg.map_cost == "wk" else "Unweighted")
            + " RMS heave acceleration against the worst corner's RMS travel (left) and RMS dynamic tyre load (right), "
            "all relative to passive. Grey line: the full-car LQR frontier (no preview; pitch and roll ≤ passive), one "
            "budget varied with the other at passive's. Filled squares: measured; hollow: the frontier at that "
            "controller's own per-corner budget, dotted: its distance (pp). docs/frontier.md."
        ),
    ),
)


# ---------------------------------------------------------------------------------------------- helpers


def _fmt(v: float, digits: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    if v == 0:
        return "0"
    if abs(v) >= 1e4 or abs(v) < 1e-3:
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}"


def _vs(v: float, ref: float) -> str:
    if not (math.isfinite(v) and math.isfinite(ref)) or ref == 0:
        return _fmt(v)
    return f"{_fmt(v)} ({100 * (v - ref) / abs(ref):+.0f} %)"


def _cal_args(d: ReportData) -> str:
    return "".join(f" --calibration {c.source}" for c in d.cals) if len(d.cals) > 1 or d.cals[0].source else ""


def _figs(refs: dict[str, FigureRef], *anchors: str) -> str:
    return "".join(figure(refs[a]) for a in anchors if a in refs)


# ---------------------------------------------------------------------------------------------- sections


def _scenario(d: ReportData, refs: dict[str, FigureRef]) -> str:
    cfg, v = d.cfg, d.cals[0].vehicle
    ramp = next(iter(d.ramp.values()))
    ver = software_version()
    rows = [
        ("limited ramp (paper figure 5)", str(ramp.road) + f", {ramp.t_s[-1] + ramp.control_period_s:g} s", ""),
        (
            "vehicle speed",
            f"{v.speed_m_per_s:g} m/s (rear input delayed by (a+b)/v = {v.wheelbase_m / v.speed_m_per_s:.3f} s)",
            "",
        ),
        (
            "control rate / plant",
            f"{d.cals[0].timing.control_rate_hz:g} Hz, RK4 × {d.cals[0].timing.plant_substeps} per "
            "period, force held (ZOH)",
            "",
        ),
        (
            "ISO 8608 roads",
            ", ".join(c.label for c in cfg.road_cases) + f"; seeds {list(cfg.random_seeds)} × "
            f"{cfg.random_duration_s:g} s, coherent left/right tracks",
            "",
        ),
        (
            "frequency responses",
            f"sine dwells, A(f) = min({cfg.frf_settings.amplitude_m * 1e3:g} mm, "
            f"{cfg.frf_settings.max_road_velocity_m_s:g} m/s / 2πf), {cfg.frf_settings.settle_s:g} s settling + "
            f"{cfg.frf_settings.periods} periods fitted; grid {cfg.frf_per_octave:g}/octave + mode points "
            f"{'on' if cfg.frf_mode_points else 'off'} + {cfg.frf_passes} refinement pass(es), "
            f"{cfg.frf_f_range_hz[0]:g}-{cfg.frf_f_range_hz[1]:g} Hz",
            "",
        ),
        ("figure 15 masses", ", ".join(f"{v.sprung_mass_kg + p:g} kg" for p in cfg.payloads_kg), ""),
        (
            "configuration",
            cfg.name + (" (shorter runs, coarser grids: not the report of record)" if cfg.name == "quick" else ""),
            "",
        ),
        ("software", f"frac {ver['frac']}, commit {ver['commit']}", ""),
    ]
    ids = [calibration_id(c, n) for c, n in zip(d.cals, d.names, strict=True)]
    cal_rows = [(i.name, i.path, i.sha256[:16], i.schema_version, "yes" if i.packaged else "no") for i in ids]
    paper_rows = []
    for row in PAPER_VALUES:
        cells: list[object] = [row.source, row.symbol, row.unit, _fmt(row.value, 4)]
        for cal in d.cals:
            used = value_in(cal, row)
            text = (
                "—"
                if used is None
                else (_fmt(used, 4) if isinstance(used, float) else ", ".join(_fmt(u, 4) for u in used))
            )
            cells.append(("html", esc(text), "" if same(row, used) else "differs"))
        paper_rows.append(cells)
    body = (
        table(["item", "value"], [r[:2] for r in rows], text_columns=2)
        + "<h3>Calibrations</h3>"
        + table(["name", "file", "SHA-256 (first 16)", "schema", "shipped"], cal_rows, text_columns=3)
        + '<h3>The paper\'s values (Appendices B, C; §3) beside the ones used</h3><p class="note">Highlighted: '
        "the calibration differs from the paper; “—”: the calibration has no such parameter.</p>"
        + table(["source", "symbol", "unit", "paper", *(f"used: {n}" for n in d.names)], paper_rows, text_columns=3)
    )
    return body


def _ramp_section(d: ReportData, refs: dict[str, FigureRef]) -> str:
    series = [*d.compared, *d.fixed]
    base = d.ramp["passive"].metrics()
    rows = []
    for key in HEADLINE_KEYS:
        cells: list[object] = [key]
        for s in series:
            v = d.ramp[s.key].metrics()[key]
            cells.append(_fmt(v) if s.key == "passive" or key in ("gap_loss_corners",) else _vs(v, base[key]))
        rows.append(cells)
    return (
        _figs(refs, "fig6", "fig7", "fig8", "fig9", "fig10")
        + "<h3>Ramp metrics (change vs passive)</h3>"
        + table(["metric", *(s.label for s in series)], rows)
        + '<p class="note">Definitions: docs/metrics.md.</p>'
    )


def _band_peak(fr: FrequencyResponse, out: str, band: tuple[float, float]) -> tuple[float, float]:
    keep = (fr.frequencies_hz >= band[0]) & (fr.frequencies_hz <= band[1])
    g = fr.gains[out][keep]
    i = int(np.argmax(g))
    return 20 * math.log10(g[i]), float(fr.frequencies_hz[keep][i])


def _frf_section(d: ReportData, refs: dict[str, FigureRef]) -> str:
    rows = []
    for s in d.compared:
        fr = d.frf[s.key][("heave", 0.0)]
        b = _band_peak(fr, "bounce_m", claims_mod.BODY_BAND_HZ)
        a = _band_peak(fr, "bounce_acc_m_s2", claims_mod.WHEEL_BAND_HZ)
        tyre = [_band_peak(fr, f"dynamic_tyre_force_n_{c}", claims_mod.WHEEL_BAND_HZ) for c in CORNERS]
        pitch, roll = d.frf[s.key].get(("pitch", 0.0)), d.frf[s.key].get(("roll", 0.0))
        p = _band_peak(pitch, "pitch_acc_rad_s2", claims_mod.BODY_BAND_HZ) if pitch else (math.nan, math.nan)
        r = _band_peak(roll, "roll_acc_rad_s2", claims_mod.BODY_BAND_HZ) if roll else (math.nan, math.nan)
        n = sum(len(fr.frequencies_hz) for (_e, pay), fr in d.frf[s.key].items() if pay == 0.0)
        rows.append(
            [
                s.label,
                f"{b[0]:.1f} @ {b[1]:.2f}",
                f"{p[0]:.1f} @ {p[1]:.2f}" if math.isfinite(p[0]) else "not measured",
                f"{r[0]:.1f} @ {r[1]:.2f}" if math.isfinite(r[0]) else "not measured",
                f"{a[0]:.1f} @ {a[1]:.2f}",
                " / ".join(f"{t[0]:.1f}" for t in tyre),
                n,
            ]
        )
    return (
        _figs(refs, "fig11", "fig12", "fig13", "fig14")
        + "<h3>Band peaks (dB @ Hz)</h3>"
        + table(
            [
                "series",
                "bounce 0.5-2 Hz",
                "pitch acc. 0.5-2 Hz",
                "roll acc. 0.5-2 Hz",
                "body acc. 6-15 Hz",
                "tyre load FL/FR/RL/RR 6-15 Hz",
                "dwells",
            ],
            rows,
        )
    )


def _mass_section(d: ReportData, refs: dict[str, FigureRef]) -> str:
    rows = []
    m0 = d.cals[0].vehicle.sprung_mass_kg
    for p in d.cfg.payloads_kg:
        base = d.frf["passive"].get(("heave", p))
        if base is None:
            continue
        cells: list[object] = [f"{m0 + p:g}", f"{_band_peak(base, 'bounce_m', claims_mod.BODY_BAND_HZ)[0]:.1f}"]
        for s in d.floats:
            fr = d.frf[s.key].get(("heave", p))
            if fr is None:
                cells.append("n/a")
                continue
            peak = _band_peak(fr, "bounce_m", claims_mod.BODY_BAND_HZ)[0]
            cells.append(f"{peak:.1f} ({peak - _band_peak(base, 'bounce_m', claims_mod.BODY_BAND_HZ)[0]:+.1f})")
        rows.append(cells)
    return (
        _figs(refs, "fig15")
        + "<h3>Bounce peak 0.5-2 Hz, dB (change vs passive at the same mass)</h3>"
        + table(["sprung mass (kg)", "passive", *(s.label for s in d.floats)], rows)
    )


RANDOM_COLUMNS = (
    "Wk RMS heave (m/s²)",
    "VDV (m/s^1.75)",
    "RMS heave (m/s²)",
    "RMS pitch acc. (rad/s²)",
    "RMS roll acc. (rad/s²)",
    "max RMS travel (mm)",
    "max peak travel (mm)",
    "max RMS tyre load / static",
    "max peak unload / static",
    "max RMS force (N)",
    "peak force (N)",
)


def _random_values(d: ReportData, key: str, case: str) -> list[float]:
    r = d.random[key][case]
    m = r.measurement
    return [
        m.heave_acc_wk_rms_m_s2,
        r.vdv_m_s175,
        m.heave_acc_rms_m_s2,
        float(m.attitude_acc_rms_rad_s2[0]),
        float(m.attitude_acc_rms_rad_s2[1]),
        1e3 * float(np.max(m.travel_rms_m)),
        1e3 * float(np.max(m.travel_peak_m)),
        float(np.max(m.tyre_load_rms_ratio)),
        r.tyre_unload_peak_ratio_max,
        float(np.max(m.force_rms_n)),
        r.force_peak_n,
    ]


def _random_section(d: ReportData, refs: dict[str, FigureRef]) -> str:
    parts = [_figs(refs, "fig-random-psd", "fig-random-dist")]
    for case in d.cfg.road_cases:
        base = _random_values(d, "passive", case.key)
        rows = []
        for s in d.compared:
            vals = _random_values(d, s.key, case.key)
            rows.append(
                [s.label, *(_fmt(v) if s.key == "passive" else _vs(v, b) for v, b in zip(vals, base, strict=True))]
            )
        parts.append(
            f'<h3 id="tab-random-{esc(case.key)}">{esc(case.label)}: RMS and VDV (change vs passive), '
            f"{len(d.cfg.random_seeds)} seed(s) × {d.cfg.random_duration_s:g} s pooled</h3>"
            + table(["series", *RANDOM_COLUMNS], rows)
        )
    parts.append(
        '<p class="note" id="tab-random">VDV is per record (grows with its length: compare equal lengths); '
        "RMS pooled over seeds; per-corner figures are the worst corner.</p>"
    )
    return "".join(parts)


def _frontier_section(d: ReportData, refs: dict[str, FigureRef]) -> str:
    rows = []
    for case in d.cfg.road_cases:
        fr = d.frontiers[case.key]
        for cost in d.cfg.frontier_costs:
            p = d.map_points.get((case.key, cost, 1.0, 1.0))
            if p is not None:
                rows.append(
                    [case.label, "frontier at passive's budget", cost, "—", f"{fr.gain_pp(p):+.1f} %", "—", "—", "—"]
                )
        for s in d.compared:
            dist = d.distances.get(s.key, {}).get(case.key)
            if dist is None:
                continue
            for cost in d.cfg.frontier_costs:
                rows.append(
                    [
                        case.label,
                        s.label,
                        cost,
                        f"{dist.controller_gain_pp[cost]:+.1f} %",
                        f"{dist.frontier_gain_pp[cost]:+.1f} %",
                        f"{dist.distance_pp[cost]:+.1f} pp",
                        f"×{float(np.max(dist.travel_ratio)):.2f}",
                        f"×{float(np.max(dist.tyre_ratio)):.2f}",
                    ]
                )
    return (
        _figs(refs, "fig-map") + '<h3 id="tab-frontier">Distance to the frontier (gain = RMS heave reduction vs '
        "passive)</h3>"
        + table(
            [
                "road",
                "series",
                "heave cost",
                "gain",
                "frontier at its budget",
                "distance",
                "worst travel vs passive",
                "worst tyre load vs passive",
            ],
            rows,
            text_columns=3,
        )
    )


def _claims_section(d: ReportData, refs: dict[str, FigureRef], rows: Sequence[claims_mod.ClaimRow]) -> str:
    cls = {claims_mod.HOLDS: "holds", claims_mod.PARTLY: "partly", claims_mod.FAILS: "fails"}
    out_rows, attrs = [], []
    for row in rows:
        c = row.claim
        links = " ".join(f'<a href="#{esc(a)}">{esc(a)}</a>' for a in c.anchors)
        cells: list[object] = [c.number, ("html", f"“{esc(c.quote)}”", "quote"), c.where, c.criterion]
        for o in row.outcomes if c.about_frac else row.outcomes * len(d.floats):
            cells.append(
                (
                    "html",
                    f'<span class="verdict {cls[o.verdict]}">{esc(o.verdict)}</span> <br>{esc(o.measured)}',
                    f"text {cls[o.verdict]}",
                )
            )
        cells.append(("html", links, "text"))
        out_rows.append(cells)
        attrs.append(f'data-claim="{c.number}"')
    counts = {v: sum(o.verdict == v for r in rows for o in r.outcomes) for v in cls}
    summary = "".join(f'<span class="verdict {cls[v]}">{n} {esc(v)}</span>' for v, n in counts.items())
    heads = [
        "#",
        "claim (paper, verbatim)",
        "where",
        "criterion",
        *(f"{s.label}: verdict, measured" for s in d.floats),
        "plots",
    ]
    return (
        f'<p class="summary">{summary}</p>'
        + table(heads, out_rows, text_columns=4, cls="claims", row_attrs=attrs)
        + '<p class="note">Claims about FLC or PID are decided once and repeated per column. Thresholds and '
        'bands: docs/report.md ("How claims are decided").</p>'
    )


def _evidence_section(d: ReportData, refs: dict[str, FigureRef]) -> str:
    parts = ["<h3>Fixed-point law (C, SIL) against the float reference</h3>"]
    rows = []
    for s in d.floats:
        for e in d.fixed_vs_float.get(s.key, []):
            worst = max((abs(v) for v in e.metric_difference_percent.values() if math.isfinite(v)), default=math.nan)
            which = max(
                e.metric_difference_percent,
                key=lambda k: (
                    abs(e.metric_difference_percent[k]) if math.isfinite(e.metric_difference_percent[k]) else -1.0
                ),
            )
            rows.append(
                [
                    s.label,
                    e.road,
                    f"{e.duration_s:g} s",
                    f"{e.max_force_difference_n:.2f}",
                    f"{e.peak_force_n:.0f}",
                    f"{worst:.3f} % ({which})",
                ]
            )
    parts.append(
        table(
            [
                "calibration",
                "road",
                "length",
                "max |F_fixed − F_float| (N)",
                "peak |F| (N)",
                "largest headline-metric difference",
            ],
            rows,
            text_columns=2,
        )
    )
    h = d.sil_vs_hil
    if h is not None:
        parts.append(
            "<h3>SIL against HIL in lockstep (must be 0)</h3>"
            + table(
                [
                    "road",
                    "cycles",
                    "max |F_HIL − F_SIL| (N)",
                    "cycles that differ",
                    "body and deflection states equal",
                    "peak |F| (N)",
                    "cycles without a command",
                    "HIL wall time (s)",
                ],
                [
                    [
                        h.road,
                        h.cycles,
                        _fmt(h.max_force_difference_n),
                        h.differing_cycles,
                        "yes" if h.body_states_equal else "NO",
                        f"{h.peak_force_n:.0f}",
                        h.cycles_without_command,
                        f"{h.wall_s:.1f}",
                    ]
                ],
                text_columns=1,
            )
        )
    parts.append(
        "<h3>FAM tables (Table 1) against the exact Mamdani centroid</h3>"
        + table(
            ["calibration", "λ: max error / span", "K_D: max error / span", "inputs"],
            [
                [
                    s.label,
                    _fam_error_cell(d.fam_error[s.key], "lambda"),
                    _fam_error_cell(d.fam_error[s.key], "kd"),
                    f"{d.fam_error[s.key]['points']:.0f}",
                ]
                for s in d.floats
                if s.key in d.fam_error
            ],
        )
    )
    parts.append(_target_table(d))
    timing = [[k, f"{v:.1f}"] for k, v in d.timings_s.items()]
    parts.append("<h3>How long this report took</h3>" + table(["stage", "wall time (s)"], timing))
    return "".join(parts)


def _fam_error_cell(err: dict[str, float], name: str) -> str:
    """The error as a share of the span, or "… of the value (flat)" for an output that is the same for every input."""
    if err.get(f"{name}_scale", 0.0) == 1.0:
        return f"{err[name]:.2e} of the value (flat)"
    return f"{err[name]:.2e}"


def _target_table(d: ReportData) -> str:
    t = d.target
    if t is None:
        return (
            '<h3>Cortex-M</h3><p class="note">No result of <code>benchmarks/bench_target.py</code> in this '
            "checkout (build/bench_target.json): run it where the cross toolchain and QEMU are installed.</p>"
        )
    rows = []
    for key, name in t.get("targets", {}).items():
        h = t["headline"][key]
        sizes = t.get("sizes", {}).get(key, {})
        state = t.get("state_bytes", {}).get(key, {})
        stack = t.get("stack", {}).get(key, {})
        ctl, app = sizes.get("controller", {}), sizes.get("ecu_app", {})
        rows.append(
            [
                name,
                h["median_iso8608c"],
                h["max_all_cases"],
                h["target_max"],
                f"{ctl.get('flash')} / {ctl.get('flash_max')}",
                f"{app.get('flash')} / {app.get('flash_max')}",
                f"{state.get('frac_state_law')} / {state.get('frac_state_app')}",
                f"{max(stack.get('step4', {0: 0}).values())} / {max(stack.get('app_rx_step', {0: 0}).values())}",
            ]
        )
    return (
        f"<h3>Cortex-M (benchmarks/bench_target.py of {esc(t.get('date_utc', '?'))}, commit "
        f"{esc(t.get('commit', '?'))})</h3>"
        + table(
            [
                "target",
                "step from raw, median ISO C (instr.)",
                "max, all cases (instr.)",
                "target (instr.)",
                "law flash / budget (B)",
                "ECU app flash / budget (B)",
                "law / app context RAM (B)",
                "stack step / app rx (B)",
            ],
            rows,
        )
        + '<p class="note">Instructions under QEMU -icount (docs/porting.md); flash from the linker map (-Os); '
        "context RAM = sizeof the structs the integrator allocates; stack measured (paint and scan).</p>"
    )


def sections(
    d: ReportData, refs: dict[str, FigureRef], claim_rows: Sequence[claims_mod.ClaimRow]
) -> list[tuple[str, str, str]]:
    """(anchor, navigation label, HTML) of the eight sections in order."""
    cal = _cal_args(d)
    fixed = ",".join(sorted({s.controller for s in d.fixed}))
    case_cmds = "; ".join(
        f"frac simulate --road iso8608 --road-option road_class={c.road_class} --speed "
        f"{c.speed_m_per_s:g} --duration {d.cfg.random_duration_s:g} --road-option seed=S"
        for c in d.cfg.road_cases
    )
    specs = [
        ("scenario", "Scenario", "Scenario and calibration", f"frac calibration{cal}", _scenario(d, refs)),
        (
            "ramp",
            "Ramp",
            "Limited ramp: figures 6-10",
            f"frac simulate --road ramp --controller passive,flc,pid,frac,{fixed}{cal}",
            _ramp_section(d, refs),
        ),
        (
            "frf",
            "FRF",
            "Frequency responses: figures 11-14",
            f"frac frf --controller passive,flc,pid,frac-dense --per-octave {d.cfg.frf_per_octave:g} --passes "
            f"{d.cfg.frf_passes}{cal}",
            _frf_section(d, refs),
        ),
        (
            "mass",
            "Mass",
            "Sprung-mass variation: figure 15",
            f"frac frf --excitation heave --controller passive,frac-dense --payload-kg "
            f"{','.join(f'{p:g}' for p in d.cfg.payloads_kg)}{cal}",
            _mass_section(d, refs),
        ),
        (
            "random",
            "Random roads",
            "Random roads (ISO 8608)",
            case_cmds + f"; or all at once: frac report{cal}",
            _random_section(d, refs),
        ),
        (
            "frontier",
            "Trade-off",
            "Trade-off map on the full-car LQR frontier",
            f"frac frontier --controller passive,flc,pid,frac --seeds {len(d.cfg.random_seeds)} --duration "
            f"{d.cfg.random_duration_s:g}{cal}",
            _frontier_section(d, refs),
        ),
        (
            "claims",
            "Claims",
            "The paper's claims, checked",
            f"frac report{cal}  (generated from the data above)",
            _claims_section(d, refs, claim_rows),
        ),
        (
            "evidence",
            "Evidence",
            "Implementation evidence",
            "pytest tests/python/test_fixed_vs_float.py tests/python/test_hil_cases.py -s; "
            "frac hil --road ramp --duration "
            f"{d.cfg.hil_duration_s:g} --out results/hil; frac simulate --road ramp --controller frac-fixed --duration "
            f"{d.cfg.hil_duration_s:g}; frac compare results/simulate results/hil; "
            "python benchmarks/bench_target.py",
            _evidence_section(d, refs),
        ),
    ]
    return [(a, nav, section(a, i + 1, title, cmd, body)) for i, (a, nav, title, cmd, body) in enumerate(specs)]
