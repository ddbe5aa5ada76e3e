"""Ride, handling and actuator figures of a simulated (or measured) run.

Pure numpy functions on uniformly sampled time series: ``t_s`` is (T,) seconds,
signals are (T,) or (T, k) with time along axis 0; per-column results come back
as (k,) arrays. :func:`ride_metrics` takes a whole run as plain arrays and returns
a flat ``dict`` name -> float with stable snake_case keys that carry their unit
(``bounce_rms_m``, ``vdv_m_s175``, ``force_peak_n_FL`` ...); :data:`HEADLINE_KEYS`
is the short ordered subset for a compact table. Every metric is defined in
``docs/metrics.md``.

Conventions: bounce, pitch and roll are body motions about static equilibrium
(m, rad); deflections are ``x_i − y_i`` (m, 0 at static equilibrium); tyre forces
are the *dynamic* tyre loads, i.e. the deviation from the static load (N,
positive = more load); actuator forces are the applied forces u_i (N).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frac.corners import CORNERS
from frac.iso2631 import WK, apply_weighting, vibration_dose_value

FloatArray = NDArray[np.float64]


class MetricsError(ValueError):
    """Input a metric cannot use (shape, sampling, parameter); one-line message."""


# ---------------------------------------------------------------------------
# Checks


def sample_rate_hz(t_s: ArrayLike) -> float:
    """Sample rate of a uniform time vector, Hz; raises :class:`MetricsError` if not uniform."""
    t = np.asarray(t_s, dtype=np.float64)
    if t.ndim != 1 or t.size < 2:
        raise MetricsError(f"time must be a 1-D array of >= 2 samples, got shape {t.shape}")
    dt = np.diff(t)
    mean_dt = float((t[-1] - t[0]) / (t.size - 1))
    if not math.isfinite(mean_dt) or mean_dt <= 0.0:
        raise MetricsError("time must be finite and strictly increasing")
    if np.max(np.abs(dt - mean_dt)) > 1e-6 * mean_dt + 1e-12:
        raise MetricsError("time must be uniformly sampled (max step deviation > 1e-6 of the step)")
    return 1.0 / mean_dt


def _signal(x: ArrayLike, n: int, name: str, columns: int | None = None) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape[:1] != (n,) or a.ndim > 2:
        raise MetricsError(f"'{name}' must have {n} samples along axis 0 (shape ({n},) or ({n}, k)), got {a.shape}")
    if columns is not None and (a.ndim != 2 or a.shape[1] != columns):
        raise MetricsError(f"'{name}' must have shape ({n}, {columns}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise MetricsError(f"'{name}' contains non-finite values")
    return a


def _columns(x: ArrayLike) -> FloatArray:
    """(T,) -> (T, 1); (T, k) unchanged."""
    a = np.asarray(x, dtype=np.float64)
    return a[:, None] if a.ndim == 1 else a


def _scalar_or_array(x: FloatArray) -> FloatArray | float:
    return float(x) if np.ndim(x) == 0 else x


# ---------------------------------------------------------------------------
# Amplitude


def rms(x: ArrayLike) -> FloatArray | float:
    """Root mean square along axis 0 (mean over samples), unit of x. A/√2 for a sine over whole periods."""
    a = np.asarray(x, dtype=np.float64)
    return _scalar_or_array(np.sqrt(np.mean(a**2, axis=0)))


def peak_abs(x: ArrayLike) -> FloatArray | float:
    """Largest magnitude max |x| along axis 0, unit of x."""
    a = np.asarray(x, dtype=np.float64)
    return _scalar_or_array(np.max(np.abs(a), axis=0))


def settling_time_s(
    t_s: ArrayLike,
    x: ArrayLike,
    *,
    band_percent: float = 2.0,
    band_abs: float | None = None,
    target: float | None = None,
) -> float:
    """Time at which ``x`` (T,) enters, for the last time, the band ``|x − target| <= band``, s.

    ``target`` defaults to the last sample (the final value). The band is
    ``band_abs`` (unit of x) if given, else ``band_percent`` % of the peak
    ``max |x − target|``. The exit-to-entry crossing is linearly interpolated
    between samples. Returns ``t_s[0]`` if x never leaves the band and NaN if it
    is outside the band at the last sample. Times are absolute (same origin as t_s).
    """
    t = np.asarray(t_s, dtype=np.float64)
    sample_rate_hz(t)
    v = _signal(x, t.size, "x")
    if v.ndim != 1:
        raise MetricsError(f"settling time takes a 1-D signal, got shape {v.shape}")
    final = float(v[-1]) if target is None else float(target)
    deviation = np.abs(v - final)
    if band_abs is not None:
        if not band_abs > 0.0:
            raise MetricsError(f"band_abs must be > 0, got {band_abs!r}")
        band = float(band_abs)
    else:
        if not 0.0 < band_percent < 100.0:
            raise MetricsError(f"band_percent must be in (0, 100), got {band_percent!r}")
        band = band_percent / 100.0 * float(np.max(deviation))
    outside = np.flatnonzero(deviation > band)
    if outside.size == 0:
        return float(t[0])
    last = int(outside[-1])
    if last == t.size - 1:
        return math.nan
    d0, d1 = deviation[last], deviation[last + 1]
    return float(t[last] + (d0 - band) / (d0 - d1) * (t[last + 1] - t[last]))


# ---------------------------------------------------------------------------
# Suspension working space


def residual_deflection_m(t_s: ArrayLike, deflection_m: ArrayLike, *, tail_s: float = 0.5) -> FloatArray | float:
    """Mean deflection over the final ``tail_s`` seconds of the record, m (signed, per column).

    After a transient road (ramp, bump) a suspension that keeps its working
    space returns to 0; a non-zero residual is the paper's "suspension gap loss".
    """
    t = np.asarray(t_s, dtype=np.float64)
    sample_rate_hz(t)
    d = _signal(deflection_m, t.size, "deflection_m")
    if not 0.0 < tail_s <= t[-1] - t[0]:
        raise MetricsError(f"tail_s must be in (0, record length {t[-1] - t[0]:g} s], got {tail_s!r}")
    tail = t >= t[-1] - tail_s
    return _scalar_or_array(np.mean(d[tail], axis=0))


def gap_loss(
    t_s: ArrayLike, deflection_m: ArrayLike, *, tolerance_m: float = 0.002, tail_s: float = 0.5
) -> NDArray[np.bool_]:
    """Per column: True where |residual deflection| exceeds ``tolerance_m`` (the suspension has not returned)."""
    if not tolerance_m > 0.0:
        raise MetricsError(f"tolerance_m must be > 0, got {tolerance_m!r}")
    residual = np.atleast_1d(residual_deflection_m(t_s, deflection_m, tail_s=tail_s))
    return np.abs(residual) > tolerance_m


# ---------------------------------------------------------------------------
# Road holding


def _static_loads(static_load_n: ArrayLike, columns: int) -> FloatArray:
    s = np.asarray(static_load_n, dtype=np.float64)
    if s.shape != (columns,) or not np.all(np.isfinite(s)) or np.any(s <= 0.0):
        raise MetricsError(f"static_load_n must be {columns} positive loads in N, got {s.tolist()}")
    return s


def tyre_load_rms_ratio(dynamic_tyre_force_n: ArrayLike, static_load_n: ArrayLike) -> FloatArray:
    """RMS of the dynamic tyre load divided by the static load, per corner (dimensionless)."""
    f = _columns(dynamic_tyre_force_n)
    s = _static_loads(static_load_n, f.shape[1])
    return np.sqrt(np.mean(f**2, axis=0)) / s


def tyre_unload_peak_ratio(dynamic_tyre_force_n: ArrayLike, static_load_n: ArrayLike) -> FloatArray:
    """Largest load *loss* over the static load, per corner: max(0, max(−F_dyn)) / F_static.

    1.0 means the tyre force reached zero: the wheel left the ground (a linear
    tyre model would then pull the car down, which a real tyre cannot).
    """
    f = _columns(dynamic_tyre_force_n)
    s = _static_loads(static_load_n, f.shape[1])
    return np.maximum(0.0, np.max(-f, axis=0)) / s


# ---------------------------------------------------------------------------
# Actuator


def force_rate_n_per_s(t_s: ArrayLike, force_n: ArrayLike) -> FloatArray:
    """First difference of the force over the sample period, dF/dt in N/s, shape (T − 1, ...)."""
    t = np.asarray(t_s, dtype=np.float64)
    fs = sample_rate_hz(t)
    f = _signal(force_n, t.size, "force_n")
    return np.diff(f, axis=0) * fs


def chatter_rms_n_per_s(t_s: ArrayLike, force_n: ArrayLike) -> FloatArray | float:
    """Chattering index: RMS of dF/dt, N/s (per column). A ramp of slope k gives k."""
    return rms(force_rate_n_per_s(t_s, force_n))


def chatter_reversals(
    t_s: ArrayLike, force_n: ArrayLike, *, threshold_n_per_s: float = 1.0e4
) -> NDArray[np.int64]:
    """Count of dF/dt sign reversals between consecutive samples that both exceed the threshold, per column.

    A smooth force reverses its rate through small values and is not counted
    (a 4000 N, 10 Hz sine at 1 kHz gives 0 with the default 1e4 N/s = 10 N per
    1 ms step); sample-to-sample switching of a chattering law is counted once
    per reversal.
    """
    if not threshold_n_per_s > 0.0:
        raise MetricsError(f"threshold_n_per_s must be > 0, got {threshold_n_per_s!r}")
    r = force_rate_n_per_s(t_s, force_n)
    r2 = r.reshape(r.shape[0], -1)
    big = np.abs(r2) > threshold_n_per_s
    flips = (r2[:-1] * r2[1:] < 0.0) & big[:-1] & big[1:]
    counts = np.sum(flips, axis=0).astype(np.int64)
    return counts if r.ndim == 2 else counts.reshape(())


# ---------------------------------------------------------------------------
# The whole run

_PER_CORNER = (
    "deflection_rms_m",
    "deflection_peak_m",
    "deflection_residual_m",
    "tyre_load_rms_ratio",
    "tyre_unload_peak_ratio",
    "force_peak_n",
    "force_rms_n",
    "chatter_rms_n_per_s",
    "chatter_reversals",
)

RIDE_METRIC_KEYS: tuple[str, ...] = (
    "bounce_rms_m",
    "bounce_peak_m",
    "pitch_rms_rad",
    "pitch_peak_rad",
    "roll_rms_rad",
    "roll_peak_rad",
    "bounce_acc_rms_m_s2",
    "bounce_acc_peak_m_s2",
    "pitch_acc_rms_rad_s2",
    "pitch_acc_peak_rad_s2",
    "roll_acc_rms_rad_s2",
    "roll_acc_peak_rad_s2",
    "bounce_acc_wk_rms_m_s2",
    "vdv_m_s175",
    "bounce_settling_s",
    "pitch_settling_s",
    "roll_settling_s",
    *(f"{name}_{corner}" for name in _PER_CORNER for corner in CORNERS),
    "deflection_rms_m_max",
    "deflection_peak_m_max",
    "deflection_residual_m_max",
    "gap_loss_corners",
    "tyre_load_rms_ratio_max",
    "tyre_unload_peak_ratio_max",
    "force_peak_n_max",
    "chatter_rms_n_per_s_max",
    "chatter_reversals_total",
)
"""Every key :func:`ride_metrics` returns, in its order (``gap_loss_corners`` only for a transient road).
Names are stable: results files depend on them."""

HEADLINE_KEYS: tuple[str, ...] = (
    "bounce_acc_wk_rms_m_s2",
    "vdv_m_s175",
    "bounce_peak_m",
    "pitch_acc_rms_rad_s2",
    "roll_acc_rms_rad_s2",
    "bounce_settling_s",
    "deflection_rms_m_max",
    "deflection_peak_m_max",
    "gap_loss_corners",
    "tyre_load_rms_ratio_max",
    "force_peak_n_max",
    "chatter_rms_n_per_s_max",
)
"""Short ordered subset of :data:`RIDE_METRIC_KEYS` for a compact comparison table."""


def ride_metrics(
    t_s: ArrayLike,
    bounce_m: ArrayLike,
    pitch_rad: ArrayLike,
    roll_rad: ArrayLike,
    bounce_acc_m_s2: ArrayLike,
    pitch_acc_rad_s2: ArrayLike,
    roll_acc_rad_s2: ArrayLike,
    deflection_m: ArrayLike,
    tyre_force_n: ArrayLike,
    static_load_n: ArrayLike,
    force_n: ArrayLike,
    *,
    gap_tolerance_m: float = 0.002,
    tail_s: float = 0.5,
    settling_band_percent: float = 2.0,
    reversal_threshold_n_per_s: float = 1.0e4,
    transient_road: bool = True,
) -> dict[str, float]:
    """All figures of one run as a flat dict (keys :data:`RIDE_METRIC_KEYS`, values float).

    Args:
        t_s: (T,) uniform times, s; at least 500 Hz (Wk weighting) and longer than ``tail_s``.
        bounce_m, pitch_rad, roll_rad: (T,) body motions about static equilibrium.
        bounce_acc_m_s2, pitch_acc_rad_s2, roll_acc_rad_s2: (T,) their accelerations.
        deflection_m: (T, 4) suspension deflections x_i − y_i, m, corners FL, FR, RL, RR.
        tyre_force_n: (T, 4) dynamic tyre loads (deviation from static), N.
        static_load_n: (4,) static tyre loads, N (``Vehicle.static_tyre_load_n()``).
        force_n: (T, 4) actuator forces, N.
        gap_tolerance_m: |residual deflection| above this counts as gap loss, m.
        tail_s: final window over which the residual deflection is averaged, s.
        settling_band_percent: settling band, % of the peak deviation from the final value.
        reversal_threshold_n_per_s: dF/dt magnitude a reversal must exceed to count, N/s.
        transient_road: the road was a single event that ends level (ramp, bump). Only then is a
            residual deflection a loss of working space, so ``gap_loss_corners`` is left out otherwise
            (on a random road or a sine the suspension is still moving when the record ends).
    """
    if not gap_tolerance_m > 0.0:
        raise MetricsError(f"gap_tolerance_m must be > 0, got {gap_tolerance_m!r}")
    t = np.asarray(t_s, dtype=np.float64)
    fs = sample_rate_hz(t)
    n = t.size
    body = _body_signals(n, {"bounce": (bounce_m, "m"), "pitch": (pitch_rad, "rad"), "roll": (roll_rad, "rad")})
    acc = _body_signals(n, {"bounce_acc": (bounce_acc_m_s2, "m_s2"), "pitch_acc": (pitch_acc_rad_s2, "rad_s2"),
                            "roll_acc": (roll_acc_rad_s2, "rad_s2")})  # fmt: skip
    out = _body_metrics(t, fs, body, acc, settling_band_percent)
    out.update(
        _corner_metrics(
            t,
            deflection=_signal(deflection_m, n, "deflection_m", columns=4),
            tyre=_signal(tyre_force_n, n, "tyre_force_n", columns=4),
            static=_static_loads(static_load_n, 4),
            force=_signal(force_n, n, "force_n", columns=4),
            gap_tolerance_m=gap_tolerance_m,
            tail_s=tail_s,
            reversal_threshold_n_per_s=reversal_threshold_n_per_s,
        )
    )
    return {key: float(out[key]) for key in RIDE_METRIC_KEYS if transient_road or key != "gap_loss_corners"}


_Named = dict[str, tuple[FloatArray, str]]


def _body_signals(n: int, signals: dict[str, tuple[ArrayLike, str]]) -> _Named:
    """Each signal as a 1-D array of ``n`` samples with its unit suffix; MetricsError otherwise."""
    out: _Named = {}
    for name, (x, unit) in signals.items():
        a = _signal(x, n, f"{name}_{unit}")
        if a.ndim != 1:
            raise MetricsError(f"'{name}' must be 1-D of {n} samples, got shape {a.shape}")
        out[name] = (a, unit)
    return out


def _body_metrics(t: FloatArray, fs: float, body: _Named, acc: _Named, settling_band_percent: float) -> dict[str, Any]:
    """RMS and peak of the body motions and accelerations, Wk-weighted RMS and VDV, settling times."""
    out: dict[str, Any] = {}
    for name, (x, unit) in {**body, **acc}.items():
        out[f"{name}_rms_{unit}"] = rms(x)
        out[f"{name}_peak_{unit}"] = peak_abs(x)
    weighted = apply_weighting(acc["bounce_acc"][0], fs, WK)
    out["bounce_acc_wk_rms_m_s2"] = rms(weighted)
    out["vdv_m_s175"] = vibration_dose_value(weighted, fs)
    for name, (x, _) in body.items():
        out[f"{name}_settling_s"] = settling_time_s(t, x, band_percent=settling_band_percent)
    return out


def _corner_metrics(
    t: FloatArray,
    *,
    deflection: FloatArray,
    tyre: FloatArray,
    static: FloatArray,
    force: FloatArray,
    gap_tolerance_m: float,
    tail_s: float,
    reversal_threshold_n_per_s: float,
) -> dict[str, Any]:
    """Per-corner figures (``<name>_<corner>``) and their maxima / totals over the corners."""
    per_corner = {
        "deflection_rms_m": np.asarray(rms(deflection)),
        "deflection_peak_m": np.asarray(peak_abs(deflection)),
        "deflection_residual_m": np.asarray(residual_deflection_m(t, deflection, tail_s=tail_s)),
        "tyre_load_rms_ratio": tyre_load_rms_ratio(tyre, static),
        "tyre_unload_peak_ratio": tyre_unload_peak_ratio(tyre, static),
        "force_peak_n": np.asarray(peak_abs(force)),
        "force_rms_n": np.asarray(rms(force)),
        "chatter_rms_n_per_s": np.asarray(chatter_rms_n_per_s(t, force)),
        "chatter_reversals": chatter_reversals(t, force, threshold_n_per_s=reversal_threshold_n_per_s),
    }
    out: dict[str, Any] = {}
    for name in _PER_CORNER:
        for i, corner in enumerate(CORNERS):
            out[f"{name}_{corner}"] = per_corner[name][i]
    out["deflection_rms_m_max"] = np.max(per_corner["deflection_rms_m"])
    out["deflection_peak_m_max"] = np.max(per_corner["deflection_peak_m"])
    out["deflection_residual_m_max"] = np.max(np.abs(per_corner["deflection_residual_m"]))
    out["gap_loss_corners"] = np.sum(np.abs(per_corner["deflection_residual_m"]) > gap_tolerance_m)
    out["tyre_load_rms_ratio_max"] = np.max(per_corner["tyre_load_rms_ratio"])
    out["tyre_unload_peak_ratio_max"] = np.max(per_corner["tyre_unload_peak_ratio"])
    out["force_peak_n_max"] = np.max(per_corner["force_peak_n"])
    out["chatter_rms_n_per_s_max"] = np.max(per_corner["chatter_rms_n_per_s"])
    out["chatter_reversals_total"] = np.sum(per_corner["chatter_reversals"])
    return out
