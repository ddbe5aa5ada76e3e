"""ISO 2631-1:1997 whole-body vibration: the Wk frequency weighting, weighted RMS and VDV.

The weighting is the product of four analogue filters (ISO 2631-1 Annex A, the same
parameters as ISO 8041), with s = j 2π f and ω_i = 2π f_i:

* band-limiting high-pass  H_h = s² / (s² + ω1 s / Q1 + ω1²)
* band-limiting low-pass   H_l = ω2² / (s² + ω2 s / Q2 + ω2²)
* acceleration-velocity transition  H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)
* upward step              H_s = (s² + ω5 s / Q5 + ω5²) / (s² + ω6 s / Q6 + ω6²)

For Wk (vertical, seated/standing/recumbent z-axis): f1 = 0.4 Hz, f2 = 100 Hz,
Q1 = Q2 = 1/√2, f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91,
f6 = 3.35 Hz, Q6 = 0.91. H_s has gain (f5/f6)² ≈ 0.50 below the step and 1 above
it; with these forms |Wk| reproduces the standard's Table 3 (e.g. 0.482 at 1 Hz,
1.039 at 5 Hz).

Discretisation: each section is mapped to a digital biquad by the bilinear
transform, pre-warped at that section's own characteristic frequency (f1, f2, f4,
√(f5 f6)), so every corner lands at its analogue frequency; the cascade runs as
second-order sections from rest (zero initial state). The sample rate must be at
least 5 f2 = 500 Hz so the 100 Hz low-pass stays well below Nyquist. At 1 kHz the
digital |Wk| is within 0.03 dB of the analogue one up to 31.5 Hz, 0.07 dB at 63 Hz
and 0.3 dB at 100 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class WeightingError(ValueError):
    """Input that the weighting cannot use (sample rate, shape); one-line message."""


@dataclass(frozen=True)
class WeightingParameters:
    """Annex A parameters of one ISO 2631-1 frequency weighting (frequencies in Hz)."""

    name: str
    f1_hz: float
    q1: float
    f2_hz: float
    q2: float
    f3_hz: float
    f4_hz: float
    q4: float
    f5_hz: float
    q5: float
    f6_hz: float
    q6: float


WK = WeightingParameters(
    name="Wk",
    f1_hz=0.4,
    q1=1.0 / math.sqrt(2.0),
    f2_hz=100.0,
    q2=1.0 / math.sqrt(2.0),
    f3_hz=12.5,
    f4_hz=12.5,
    q4=0.63,
    f5_hz=2.37,
    q5=0.91,
    f6_hz=3.35,
    q6=0.91,
)


_Section = tuple[list[float], list[float], float]  # (b, a) in descending powers of s, pre-warp frequency Hz


def _analogue_sections(p: WeightingParameters) -> list[_Section]:
    w1, w2, w3, w4, w5, w6 = (2.0 * math.pi * f for f in (p.f1_hz, p.f2_hz, p.f3_hz, p.f4_hz, p.f5_hz, p.f6_hz))
    return [
        ([1.0, 0.0, 0.0], [1.0, w1 / p.q1, w1**2], p.f1_hz),
        ([0.0, 0.0, w2**2], [1.0, w2 / p.q2, w2**2], p.f2_hz),
        ([0.0, 1.0 / w3, 1.0], [1.0 / w4**2, 1.0 / (p.q4 * w4), 1.0], p.f4_hz),
        ([1.0, w5 / p.q5, w5**2], [1.0, w6 / p.q6, w6**2], math.sqrt(p.f5_hz * p.f6_hz)),
    ]


def weighting_response(f_hz: ArrayLike, params: WeightingParameters = WK) -> NDArray[np.complex128]:
    """Complex analogue response W(j 2π f) of the weighting at frequencies ``f_hz`` (Hz)."""
    s = 2j * np.pi * np.asarray(f_hz, dtype=np.float64)
    out = np.ones(s.shape, dtype=np.complex128)
    for b, a, _ in _analogue_sections(params):
        out *= np.polyval(b, s) / np.polyval(a, s)
    return out


def weighting_state_space(params: WeightingParameters = WK) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The analogue weighting as a state space ``(A (8, 8), B (8, 1), C (1, 8), D (1, 1))``.

    The four sections in cascade, two states each, diagonally balanced (scipy.linalg.matrix_balance)
    so the 100 Hz and 0.4 Hz sections sit in one well-scaled matrix; the frequency response
    ``C (sI − A)⁻¹ B + D`` equals :func:`weighting_response`.
    """
    from scipy import linalg, signal

    a, b, c, d = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    for num, den, _ in _analogue_sections(params):
        sa, sb, sc, sd = signal.tf2ss(np.trim_zeros(np.asarray(num), "f"), den)
        n = a.shape[0]  # series connection: this section is driven by the cascade so far, y = c x + d u
        a = np.block([[a, np.zeros((n, sa.shape[0]))], [sb @ c, sa]])
        b = np.vstack([b, sb @ d])
        c = np.hstack([sd @ c, sc])
        d = sd @ d
    _, (scale, _) = linalg.matrix_balance(a, permute=False, separate=True)
    return a * (1.0 / scale)[:, None] * scale[None, :], b / scale[:, None], c * scale[None, :], d


def check_sample_rate(fs_hz: float, params: WeightingParameters = WK) -> None:
    """Raise :class:`WeightingError` unless the weighting can run at ``fs_hz`` (>= 5 f2, module docstring)."""
    if not math.isfinite(fs_hz) or fs_hz < 5.0 * params.f2_hz:
        raise WeightingError(
            f"{params.name} weighting needs a sample rate >= {5.0 * params.f2_hz:g} Hz, got {fs_hz:g} Hz"
        )


def weighting_sos(fs_hz: float, params: WeightingParameters = WK) -> FloatArray:
    """Digital second-order sections (scipy ``sos`` layout, 4 rows) of the weighting at ``fs_hz``."""
    from scipy import signal

    check_sample_rate(fs_hz, params)
    rows = []
    for b, a, f_warp in _analogue_sections(params):
        fs_warped = math.pi * f_warp / math.tan(math.pi * f_warp / fs_hz)
        bz, az = signal.bilinear(b, a, fs=fs_warped)
        bz = np.concatenate([np.zeros(3 - len(bz)), bz]) if len(bz) < 3 else bz
        rows.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.array(rows)


def apply_weighting(acc: ArrayLike, fs_hz: float, params: WeightingParameters = WK) -> FloatArray:
    """Frequency-weighted acceleration (same unit and shape as ``acc``), filtered along axis 0 from rest."""
    x = np.asarray(acc, dtype=np.float64)
    if x.ndim not in (1, 2) or x.shape[0] < 2:
        raise WeightingError(f"acceleration must be (T,) or (T, k) with T >= 2, got shape {x.shape}")
    from scipy import signal

    return np.asarray(signal.sosfilt(weighting_sos(fs_hz, params), x, axis=0))


def weighted_rms(acc_m_s2: ArrayLike, fs_hz: float, params: WeightingParameters = WK) -> FloatArray | float:
    """ISO 2631-1 eq. 1: RMS of the weighted acceleration, m/s² (per column for (T, k) input)."""
    aw = apply_weighting(acc_m_s2, fs_hz, params)
    result = np.sqrt(np.mean(aw**2, axis=0))
    return float(result) if result.ndim == 0 else result


def vibration_dose_value(weighted_acc_m_s2: ArrayLike, fs_hz: float) -> FloatArray | float:
    """ISO 2631-1 eq. 9: VDV = (∫ a_w(t)^4 dt)^(1/4), m/s^1.75, trapezoidal integral over the record.

    The input must already be frequency weighted (see :func:`apply_weighting`).
    A constant a over a record of duration D = (T − 1)/fs gives a · D^(1/4).
    """
    a = np.asarray(weighted_acc_m_s2, dtype=np.float64)
    if a.ndim not in (1, 2) or a.shape[0] < 2:
        raise WeightingError(f"acceleration must be (T,) or (T, k) with T >= 2, got shape {a.shape}")
    if not math.isfinite(fs_hz) or fs_hz <= 0.0:
        raise WeightingError(f"sample rate must be > 0 Hz, got {fs_hz!r}")
    dose = np.trapezoid(a**4, dx=1.0 / fs_hz, axis=0)
    result = dose**0.25
    return float(result) if np.ndim(result) == 0 else np.asarray(result)
