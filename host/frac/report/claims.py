"""The claims table: each claim of the paper, as written, checked against this report's measurements.

Every claim is a quotation from the paper (tests check each against the seed text), the paper
figure or section it refers to, a criterion with fixed thresholds (below, and docs/report.md),
and a function that measures it. The verdict is one of :data:`HOLDS`, :data:`PARTLY`,
:data:`FAILS`, decided only from the data of the run. Claims about FRAC are decided per FRAC
calibration; claims about the FLC or PID baselines once.

Bands: "around 1 Hz" is 0.5-2 Hz (body modes: roll 0.8, pitch 1.0, bounce 1.3 Hz), "around 5 Hz"
4-6 Hz, "around 10 Hz" the wheel-hop band 6-15 Hz (wheel hop 8.1-8.5 Hz), "higher" frequencies
2-20 Hz. A band peak is the largest gain measured in the band; reductions are in dB against
passive at the same input.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from frac.corners import CORNERS
from frac.frf.closed_loop import FrequencyResponse
from frac.metrics import settling_time_s
from frac.report.config import Series
from frac.report.data import ReportData

HOLDS, PARTLY, FAILS = "holds", "partly", "does not hold"

BODY_BAND_HZ = (0.5, 2.0)
MID_BAND_HZ = (4.0, 6.0)
WHEEL_BAND_HZ = (6.0, 15.0)
HIGH_BAND_HZ = (2.0, 20.0)
#: "significantly / remarkably reduced" resonance: at least this many dB below passive (half the amplitude)
SIGNIFICANT_DB = 6.0
#: "no significant deterioration" / "no undesired resonance": at most this many dB above the reference
NEGLIGIBLE_DB = 1.0
#: a clear rise / a partial rise
CLEAR_RISE_DB = 3.0
#: "remarkably" for time-domain figures: at least this fraction better
REMARKABLE_FRACTION = 0.25
#: road holding and working space (the targets of issue 9): RMS tyre load, peak travel vs passive
TYRE_RMS_RATIO_MAX = 1.05
TRAVEL_PEAK_RATIO_MAX = 1.10
#: "highly improve the ride comfort": Wk-weighted RMS at least this fraction below passive
HIGH_COMFORT_FRACTION = 0.20
#: a suspension "keeps its initial position": |mean deflection over the last 0.5 s| within this
RESIDUAL_TOLERANCE_M = 0.002


@dataclass(frozen=True)
class Outcome:
    verdict: str
    measured: str


@dataclass(frozen=True)
class Claim:
    """One claim: the quotation, where the paper makes it, what is checked, the figures it links to."""

    number: int
    quote: str
    where: str
    criterion: str
    anchors: tuple[str, ...]
    about_frac: bool
    check: Callable[[ReportData, Series | None], Outcome]


@dataclass(frozen=True)
class ClaimRow:
    claim: Claim
    outcomes: tuple[Outcome, ...]  # one per FRAC calibration (or one for a baseline claim)


# ---------------------------------------------------------------------------------------------- helpers


def _band_peak(fr: FrequencyResponse, output: str, band: tuple[float, float]) -> float:
    f = fr.frequencies_hz
    keep = (f >= band[0]) & (f <= band[1])
    return float(np.max(fr.gains[output][keep])) if np.any(keep) else math.nan


def _db(ratio: float) -> float:
    return 20.0 * math.log10(ratio) if ratio > 0 else -math.inf


def _frf(data: ReportData, key: str, excitation: str, payload: float = 0.0) -> FrequencyResponse:
    return data.frf[key][(excitation, payload)]


def _reduction_db(
    data: ReportData, key: str, ref: str, excitation: str, output: str, band: tuple[float, float], payload: float = 0.0
) -> float:
    """How far ``key``'s band peak lies below ``ref``'s, dB (+ = lower)."""
    a = _band_peak(_frf(data, ref, excitation, payload), output, band)
    b = _band_peak(_frf(data, key, excitation, payload), output, band)
    return _db(a / b)


def _max_excess_db(
    data: ReportData, key: str, ref: str, excitation: str, output: str, band: tuple[float, float]
) -> tuple[float, float]:
    """Largest gain of ``key`` above ``ref`` at the same frequency within the band (dB, at Hz): on ``ref``'s grid
    points inside the band plus the band's two ends (interpolated in log f), so a coarse grid with no point
    inside the band still gives a figure."""
    a, b = _frf(data, ref, excitation), _frf(data, key, excitation)
    inside = a.frequencies_hz[(a.frequencies_hz > band[0]) & (a.frequencies_hz < band[1])]
    f = np.unique(np.concatenate(([band[0]], inside, [band[1]])))
    ga = np.interp(np.log(f), np.log(a.frequencies_hz), a.gains[output])
    gb = np.interp(np.log(f), np.log(b.frequencies_hz), b.gains[output])
    excess = 20.0 * np.log10(gb / ga)
    i = int(np.argmax(excess))
    return float(excess[i]), float(f[i])


def _ramp(data: ReportData, key: str) -> dict[str, float]:
    return data.ramp[key].metrics()


def _pct(new: float, old: float) -> str:
    return f"{100.0 * (new - old) / abs(old):+.0f} %" if old else "n/a"


def _count_verdict(ok: int, total: int) -> str:
    return HOLDS if ok == total else (PARTLY if ok * 2 >= total else FAILS)


# ---------------------------------------------------------------------------------------------- the checks


def _amplitudes(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    keys = {
        "bounce": "bounce_peak_m",
        "pitch": "pitch_peak_rad",
        "roll": "roll_peak_rad",
        "bounce acc.": "bounce_acc_peak_m_s2",
        "pitch acc.": "pitch_acc_peak_rad_s2",
        "roll acc.": "roll_acc_peak_rad_s2",
    }
    mine, passive, flc = _ramp(data, s.key), _ramp(data, "passive"), _ramp(data, "flc")
    worse = [
        f"{n} {_pct(mine[k], ref[k])} vs {who}"
        for n, k in keys.items()
        for who, ref in (("passive", passive), ("FLC", flc))
        if mine[k] >= ref[k]
    ]
    ok = 2 * len(keys) - len(worse)
    text = f"ramp peaks below passive and FLC in {ok}/{2 * len(keys)} comparisons"
    return Outcome(_count_verdict(ok, 2 * len(keys)), text + (f"; not: {', '.join(worse)}" if worse else ""))


def _event_start_s(data: ReportData) -> float:
    r = data.ramp["passive"]
    z = r.signals["road_height_m"][:, 0, 0]
    return float(r.t_s[int(np.argmax(z > 0.0))])


def _settling(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    t0 = _event_start_s(data)
    mine, passive = _ramp(data, s.key), _ramp(data, "passive")
    parts, ok, shorter = [], 0, 0
    for dof in ("bounce", "pitch", "roll"):
        a, p = mine[f"{dof}_settling_s"] - t0, passive[f"{dof}_settling_s"] - t0
        parts.append(f"{dof} {a:.2f} s vs {p:.2f} s")
        ok += int(a <= (1.0 - REMARKABLE_FRACTION) * p)
        shorter += int(a < p)
    verdict = HOLDS if ok == 3 else (PARTLY if ok or shorter == 3 else FAILS)
    return Outcome(verdict, "settling after the ramp (2 % band): " + "; ".join(parts))


def _no_5hz(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    excess, at = _max_excess_db(data, s.key, "passive", "heave", "bounce_acc_m_s2", MID_BAND_HZ)
    verdict = HOLDS if excess <= 0.0 else (PARTLY if excess <= NEGLIGIBLE_DB else FAILS)
    return Outcome(verdict, f"body acceleration 4-6 Hz: at most {excess:+.1f} dB vs passive (at {at:.1f} Hz)")


def _roll_vs_flc(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    a, b = _ramp(data, s.key)["roll_acc_rms_rad_s2"], _ramp(data, "flc")["roll_acc_rms_rad_s2"]
    verdict = HOLDS if a <= (1.0 - REMARKABLE_FRACTION) * b else (PARTLY if a < b else FAILS)
    return Outcome(verdict, f"ramp RMS roll acceleration {a:.3g} vs FLC {b:.3g} rad/s² ({_pct(a, b)})")


def _working_space(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    m = _ramp(data, s.key)
    residual = m["deflection_residual_m_max"]
    gap = int(m["gap_loss_corners"])
    verdict = (
        HOLDS
        if gap == 0 and residual <= RESIDUAL_TOLERANCE_M
        else (PARTLY if residual <= 2.5 * RESIDUAL_TOLERANCE_M else FAILS)
    )
    return Outcome(verdict, f"ramp: {gap} corners with gap loss; largest residual deflection {residual * 1e3:.2f} mm")


def _deflection_settling(data: ReportData, key: str) -> float:
    r = data.ramp[key]
    d = r.signals["deflection_m"][:, 0]
    return max(settling_time_s(r.t_s, d[:, j], band_abs=RESIDUAL_TOLERANCE_M, target=0.0) for j in range(4))


def _flc_slower(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    t0 = _event_start_s(data)
    mine, flc = _deflection_settling(data, s.key) - t0, _deflection_settling(data, "flc") - t0
    if math.isnan(flc):
        return Outcome(HOLDS, f"FLC's deflection does not return within ±2 mm in the record; FRAC's after {mine:.2f} s")
    verdict = HOLDS if flc >= (1.0 + REMARKABLE_FRACTION) * mine else (PARTLY if flc > mine else FAILS)
    return Outcome(verdict, f"deflection back within ±2 mm of static: FLC after {flc:.2f} s, FRAC after {mine:.2f} s")


def _no_chattering(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    ramp = int(_ramp(data, s.key)["chatter_reversals_total"])
    rough = sum(r.chatter_reversals for r in data.random[s.key].values())
    verdict = HOLDS if ramp == 0 and rough == 0 else (PARTLY if ramp == 0 else FAILS)
    return Outcome(verdict, f"force-rate reversals above 10 N per step: {ramp} on the ramp, {rough} on the ISO roads")


def _force_range(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    limit = data.cals[s.calibration].actuator.force_limit_n
    ramp = _ramp(data, s.key)["force_peak_n_max"]
    rough = max(r.force_peak_n for r in data.random[s.key].values())
    verdict = HOLDS if max(ramp, rough) < limit else (PARTLY if ramp < limit else FAILS)
    return Outcome(
        verdict, f"peak force {ramp:.0f} N on the ramp, {rough:.0f} N on the ISO roads (limit ±{limit:.0f} N)"
    )


_BODY_OUTPUTS = (
    ("heave", "bounce_m", "bounce"),
    ("pitch", "pitch_acc_rad_s2", "pitch acc."),
    ("roll", "roll_acc_rad_s2", "roll acc."),
)


def _body_resonance(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    cuts = {n: _reduction_db(data, s.key, "passive", e, o, BODY_BAND_HZ) for e, o, n in _BODY_OUTPUTS}
    worst = min(cuts.values())
    verdict = (
        HOLDS
        if worst >= SIGNIFICANT_DB
        else (PARTLY if max(cuts.values()) >= SIGNIFICANT_DB or worst >= CLEAR_RISE_DB else FAILS)
    )
    return Outcome(verdict, "0.5-2 Hz peak below passive: " + ", ".join(f"{n} {v:.1f} dB" for n, v in cuts.items()))


def _wheel_band(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    outs = (
        ("heave", "bounce_acc_m_s2", "body acc."),
        ("pitch", "pitch_acc_rad_s2", "pitch acc."),
        ("roll", "roll_acc_rad_s2", "roll acc."),
    )
    rise = {n: -_reduction_db(data, s.key, "passive", e, o, WHEEL_BAND_HZ) for e, o, n in outs}
    worst = max(rise.values())
    verdict = HOLDS if worst <= NEGLIGIBLE_DB else (PARTLY if worst <= CLEAR_RISE_DB else FAILS)
    return Outcome(verdict, "6-15 Hz peak vs passive: " + ", ".join(f"{n} {v:+.1f} dB" for n, v in rise.items()))


def _baseline_high_resonance(names: Sequence[str]) -> Callable[[ReportData, Series | None], Outcome]:
    def check(data: ReportData, s: Series | None) -> Outcome:
        parts, rises = [], 0
        for key in names:
            excess, at = _max_excess_db(data, key, "passive", "heave", "bounce_acc_m_s2", HIGH_BAND_HZ)
            parts.append(f"{data.series(key).label} up to {excess:+.1f} dB above passive (at {at:.1f} Hz)")
            rises += int(excess > NEGLIGIBLE_DB)
        verdict = HOLDS if rises == len(names) else (PARTLY if rises else FAILS)
        return Outcome(verdict, "body acceleration 2-20 Hz: " + "; ".join(parts))

    return check


def _flc_body_peak(data: ReportData, s: Series | None) -> Outcome:
    cut = _reduction_db(data, "flc", "passive", "heave", "bounce_m", BODY_BAND_HZ)
    verdict = HOLDS if cut < CLEAR_RISE_DB else (PARTLY if cut < SIGNIFICANT_DB else FAILS)
    return Outcome(verdict, f"FLC's 0.5-2 Hz bounce peak {cut:.1f} dB below passive")


def _road_holding_frf(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    rise = {
        c: -_reduction_db(data, s.key, "passive", "heave", f"dynamic_tyre_force_n_{c}", WHEEL_BAND_HZ) for c in CORNERS
    }
    limit_db = _db(TYRE_RMS_RATIO_MAX)
    worst = max(rise.values())
    verdict = HOLDS if worst <= limit_db else (PARTLY if worst <= CLEAR_RISE_DB else FAILS)
    return Outcome(
        verdict, "wheel-hop tyre-load peak vs passive: " + ", ".join(f"{c} {v:+.1f} dB" for c, v in rise.items())
    )


def _first_resonance_vs_classical(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    cuts = {
        data.series(k).label: _reduction_db(data, s.key, k, "heave", "bounce_m", BODY_BAND_HZ) for k in ("flc", "pid")
    }
    verdict = HOLDS if min(cuts.values()) >= CLEAR_RISE_DB else (PARTLY if min(cuts.values()) > 0 else FAILS)
    return Outcome(verdict, "0.5-2 Hz bounce peak below " + ", ".join(f"{n} by {v:.1f} dB" for n, v in cuts.items()))


def _mass_insensitive(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    payloads = [
        p for p in data.cfg.payloads_kg if ("heave", p) in data.frf[s.key] and ("heave", p) in data.frf["passive"]
    ]
    cuts = [_reduction_db(data, s.key, "passive", "heave", "bounce_m", BODY_BAND_HZ, p) for p in payloads]
    spread = max(cuts) - min(cuts)
    verdict = HOLDS if spread <= NEGLIGIBLE_DB and min(cuts) > 0 else (PARTLY if spread <= CLEAR_RISE_DB else FAILS)
    m0 = data.cals[s.calibration].vehicle.sprung_mass_kg
    cells = ", ".join(f"{m0 + p:g} kg {c:.1f} dB" for p, c in zip(payloads, cuts, strict=True))
    return Outcome(verdict, f"0.5-2 Hz bounce peak below passive (same mass): {cells}; spread {spread:.1f} dB")


def _comfort_vs_flc(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    parts, ok = [], 0
    for case in data.cfg.road_cases:
        a = data.random[s.key][case.key].measurement.heave_acc_wk_rms_m_s2
        b = data.random["flc"][case.key].measurement.heave_acc_wk_rms_m_s2
        parts.append(f"{case.label} {a:.3f} vs FLC {b:.3f} m/s² ({_pct(a, b)})")
        ok += int(a < b)
    return Outcome(
        _count_verdict(ok, len(parts)) if ok else FAILS, "Wk-weighted RMS heave acceleration: " + "; ".join(parts)
    )


def _comfort_space_holding(data: ReportData, s: Series | None) -> Outcome:
    assert s is not None
    parts, ok, total = [], 0, 0
    for case in data.cfg.road_cases:
        m, p = data.random[s.key][case.key], data.random["passive"][case.key]
        comfort = 1.0 - m.measurement.heave_acc_wk_rms_m_s2 / p.measurement.heave_acc_wk_rms_m_s2
        travel = float(np.max(m.measurement.travel_peak_m / p.measurement.travel_peak_m))
        tyre = float(np.max(m.measurement.tyre_load_rms_ratio / p.measurement.tyre_load_rms_ratio))
        unload = m.tyre_unload_peak_ratio_max <= p.tyre_unload_peak_ratio_max
        checks = (
            comfort >= HIGH_COMFORT_FRACTION,
            travel <= TRAVEL_PEAK_RATIO_MAX,
            tyre <= TYRE_RMS_RATIO_MAX and unload,
        )
        ok += sum(checks)
        total += len(checks)
        parts.append(
            f"{case.label}: Wk comfort {100 * comfort:+.0f} %, peak travel ×{travel:.2f}, RMS tyre load "
            f"×{tyre:.2f}, peak unload {m.tyre_unload_peak_ratio_max:.2f} vs {p.tyre_unload_peak_ratio_max:.2f}"
        )
    return Outcome(_count_verdict(ok, total) if ok else FAILS, "; ".join(parts))


# ---------------------------------------------------------------------------------------------- the table


CLAIMS: tuple[Claim, ...] = (
    Claim(
        1,
        "amplitudes of displacements and accelerations are more significantly attenuated by proposed controller "
        "than that of passive system and FLC",
        "§3, figures 6-8",
        "ramp peak bounce, pitch, roll and their accelerations below passive and FLC: all 12 holds, ≥ 6 partly",
        ("fig6", "fig7", "fig8"),
        True,
        _amplitudes,
    ),
    Claim(
        2,
        "the settling time for vibrations in actively controlled system are also remarkably reduced",
        "§3, figures 6-8",
        f"bounce, pitch, roll settling (2 % band) after the ramp ≥ {REMARKABLE_FRACTION:.0%} "
        "shorter than passive: all three holds; one, or all merely shorter, partly",
        ("fig6", "fig7", "fig8"),
        True,
        _settling,
    ),
    Claim(
        3,
        "there happens no uncomfortable resonance around 5 Hz",
        "§3, figures 6-8 (checked on figure 11)",
        f"heave body-acceleration gain 4-6 Hz nowhere above passive (≤ 0 dB holds, ≤ +{NEGLIGIBLE_DB:g} dB partly)",
        ("fig11",),
        True,
        _no_5hz,
    ),
    Claim(
        4,
        "The roll acceleration of the vehicle is remarkably decreased by proposed controller than the one of FLC",
        "§3, figure 8",
        f"ramp RMS roll acceleration ≥ {REMARKABLE_FRACTION:.0%} below FLC holds, below partly",
        ("fig8",),
        True,
        _roll_vs_flc,
    ),
    Claim(
        5,
        "suspensions do not lose their working spaces, namely they go to zero and keep their initial positions "
        "at the end of vibration",
        "§3, figure 9",
        f"no corner's mean deflection over the last 0.5 s beyond "
        f"±{RESIDUAL_TOLERANCE_M * 1e3:g} mm holds (±{2.5 * RESIDUAL_TOLERANCE_M * 1e3:g} mm partly)",
        ("fig9",),
        True,
        _working_space,
    ),
    Claim(
        6,
        "it needs additional time to reach original working space dimensions for FLC",
        "§3, figure 9",
        f"FLC's deflection returns within ±2 mm of static ≥ {REMARKABLE_FRACTION:.0%} later than FRAC's holds, "
        "later partly",
        ("fig9",),
        True,
        _flc_slower,
    ),
    Claim(
        7,
        "It is observed that no chattering happens which is harmful for mechanical components in figure 10",
        "§3, figure 10",
        "no force-rate reversal above 1e4 N/s (docs/metrics.md) on the ramp and the ISO roads holds, "
        "on the ramp only partly",
        ("fig10", "tab-random"),
        True,
        _no_chattering,
    ),
    Claim(
        8,
        "the required actuator forces are held within reasonable ranges as in the literature",
        "§4, figure 10",
        "peak force below the actuator limit on the ramp and the ISO roads holds, on the ramp only partly",
        ("fig10", "tab-random"),
        True,
        _force_range,
    ),
    Claim(
        9,
        "It is apparent from the figures that the resonance frequencies at around 1 Hz are significantly reduced "
        "by proposed controller",
        "§3, figures 11-12",
        f"0.5-2 Hz peak of bounce, pitch and roll ≥ {SIGNIFICANT_DB:g} "
        f"dB below passive: all holds; one, or all ≥ {CLEAR_RISE_DB:g} dB, partly",
        ("fig11", "fig12"),
        True,
        _body_resonance,
    ),
    Claim(
        10,
        "there are no significant deterioration observed in resonance frequencies at around 10 Hz",
        "§3, figures 11-12",
        f"6-15 Hz peak of body, pitch and roll acceleration ≤ +{NEGLIGIBLE_DB:g} dB vs passive "
        f"holds, ≤ +{CLEAR_RISE_DB:g} dB partly",
        ("fig11", "fig12"),
        True,
        _wheel_band,
    ),
    Claim(
        11,
        "it is observed that FLC causes undesired resonance frequencies at higher levels which means "
        "uncomfortable ride for passengers even than the ride with conventional ordinary uncontrolled suspensions",
        "§3, figures 11-12",
        f"FLC's body-acceleration gain 2-20 Hz above passive by > {NEGLIGIBLE_DB:g} dB somewhere",
        ("fig11",),
        False,
        _baseline_high_resonance(("flc",)),
    ),
    Claim(
        12,
        "problem with FLC on frequency responses is that it fails to fully suppress the resonance frequency of "
        "sprung mass",
        "§3, figures 11-12",
        f"FLC's 0.5-2 Hz bounce peak < {CLEAR_RISE_DB:g} dB below passive holds, < {SIGNIFICANT_DB:g} dB partly",
        ("fig11",),
        False,
        _flc_body_peak,
    ),
    Claim(
        13,
        "vehicle ride comfort is increased by proposed controller without deterioration in road holding",
        "§3, figure 13",
        f"wheel-hop (6-15 Hz) dynamic tyre-load peak ≤ passive × {TYRE_RMS_RATIO_MAX:g} "
        f"(+{_db(TYRE_RMS_RATIO_MAX):.2f} dB) on every corner holds, ≤ +{CLEAR_RISE_DB:g} dB partly",
        ("fig13",),
        True,
        _road_holding_frf,
    ),
    Claim(
        14,
        "the proposed controller remarkably reduces the first resonance frequency which belongs to sprung mass "
        "on which passengers ride and at around 1 Hz",
        "§3, figure 14",
        f"0.5-2 Hz bounce peak ≥ {CLEAR_RISE_DB:g} dB below FLC's and PID's holds, below both partly",
        ("fig14",),
        True,
        _first_resonance_vs_classical,
    ),
    Claim(
        15,
        "the undesired resonance frequencies are shown up at higher values by classical PID and Fuzzy controllers",
        "§3, figure 14",
        f"FLC's and PID's body-acceleration gain 2-20 Hz above passive by > "
        f"{NEGLIGIBLE_DB:g} dB somewhere: both holds, one partly",
        ("fig14",),
        False,
        _baseline_high_resonance(("flc", "pid")),
    ),
    Claim(
        16,
        "the success of proposed controller is insensitive to parameter changes",
        "§3, figure 15",
        f"0.5-2 Hz bounce-peak reduction vs passive (same mass) varies ≤ {NEGLIGIBLE_DB:g} dB over the masses holds, "
        f"≤ {CLEAR_RISE_DB:g} dB partly",
        ("fig15",),
        True,
        _mass_insensitive,
    ),
    Claim(
        17,
        "the designed fuzzy robust-adaptive controller improves ride comfort more successfully than fuzzy logic one",
        "abstract",
        "Wk-weighted RMS heave acceleration below FLC's on every ISO road holds, on some partly",
        ("fig-random-psd", "tab-random"),
        True,
        _comfort_vs_flc,
    ),
    Claim(
        18,
        "can highly improve the ride comfort without any degeneration in suspension working space and without "
        "losing the road holding character of the vehicle",
        "§4",
        f"on each ISO road: Wk RMS heave ≥ "
        f"{HIGH_COMFORT_FRACTION:.0%} below passive; peak travel ≤ {TRAVEL_PEAK_RATIO_MAX:g}× passive on every "
        f"corner; RMS tyre load ≤ {TYRE_RMS_RATIO_MAX:g}× passive on every corner and peak unload ≤ passive's: "
        "all holds, ≥ half partly",
        ("tab-random", "fig-random-dist", "fig-map"),
        True,
        _comfort_space_holding,
    ),
)


def evaluate(data: ReportData) -> list[ClaimRow]:
    """Every claim decided from ``data``: per FRAC calibration, or once for a baseline claim."""
    rows = []
    for claim in CLAIMS:
        series: list[Series | None] = list(data.floats) if claim.about_frac else [None]
        outcomes = tuple(claim.check(data, s) for s in series)
        rows.append(ClaimRow(claim, outcomes))
    return rows
