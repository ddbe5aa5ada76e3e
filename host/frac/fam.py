"""Exact Mamdani inference for the FRAC gain schedule (Table 1) and the classical FLC (Appendix D).

Inference: rule strength is the membership of the input (single input) or the ``min`` of
the memberships (two inputs); implication clips the consequent set at that strength
(``min``); aggregation is the pointwise ``max``; the crisp output is the centroid of the
aggregated set.

The centroid is computed **exactly**, not on a sampled universe: the aggregated set is
piecewise linear, and every place where its slope can change is one of

* a vertex of an active (clipped) triangle,
* a point where a triangle edge meets its own clip height,
* an intersection of a linear piece of one clipped triangle with a piece of another.

Between two consecutive such points the aggregate is one straight line, whose area and
first moment integrate in closed form. Only sets with non-zero height take part, so a
single-input evaluation (at most two rules fire) costs well under a microsecond.

The kernels are compiled with numba; the Python classes below are thin, typed wrappers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from frac.calibration import FlcParams, FuzzySchedule, Triangle

__all__ = [
    "CentroidScratch",
    "FlcFam",
    "ScheduleFam",
    "centroid_with_scratch",
    "clipped_union_centroid",
    "dense_lookup",
    "new_scratch",
    "schedule_input",
    "triangle_membership",
]


# ---------------------------------------------------------------------------
# numba kernels


@njit(cache=True, inline="always")
def _membership(x: float, left: float, peak: float, right: float) -> float:
    """Triangle membership; ``left == peak`` (or ``peak == right``) is a vertical edge (shoulder)."""
    if x < left or x > right:
        return 0.0
    if x <= peak:
        if peak == left:
            return 1.0
        return (x - left) / (peak - left)
    if right == peak:
        return 1.0
    return (right - x) / (right - peak)


@njit(cache=True)
def _aggregate(y: float, tris: np.ndarray, heights: np.ndarray) -> float:
    best = 0.0
    for j in range(tris.shape[0]):
        h = heights[j]
        if h <= 0.0:
            continue
        m = _membership(y, tris[j, 0], tris[j, 1], tris[j, 2])
        if m > h:
            m = h
        if m > best:
            best = m
    return best


@njit(cache=True)
def _pieces(tri: np.ndarray, h: float, out: np.ndarray) -> int:
    """Write the non-vertical linear pieces (slope, intercept) of a clipped triangle; return count."""
    left, peak, right = tri[0], tri[1], tri[2]
    n = 0
    if peak > left:
        s = 1.0 / (peak - left)
        out[n, 0] = s
        out[n, 1] = -s * left
        n += 1
    out[n, 0] = 0.0
    out[n, 1] = h
    n += 1
    if right > peak:
        s = -1.0 / (right - peak)
        out[n, 0] = s
        out[n, 1] = -s * right
        n += 1
    return n


class CentroidScratch(NamedTuple):
    """Work arrays for :func:`centroid_with_scratch`, sized by :func:`new_scratch`."""

    active: np.ndarray
    candidates: np.ndarray
    pieces_a: np.ndarray
    pieces_b: np.ndarray


@njit(cache=True)
def new_scratch(n_sets: int) -> CentroidScratch:
    """Scratch arrays for centroids over ``n_sets`` output sets (allocate once, reuse every step)."""
    return CentroidScratch(
        np.empty(n_sets, dtype=np.int64),
        np.empty(5 * n_sets + 9 * n_sets * (n_sets - 1) // 2 + 1),
        np.empty((3, 2)),
        np.empty((3, 2)),
    )


@njit(cache=True)
def centroid_with_scratch(tris: np.ndarray, heights: np.ndarray, scratch: CentroidScratch) -> float:
    """Centroid of ``max_j min(heights[j], T_j(y))`` for triangles ``tris`` (n, 3), exactly.

    Returns NaN when no set has a positive height (no rule fired): callers guarantee that
    the input sets cover the input universe, which the calibration loader checks.
    ``scratch`` comes from :func:`new_scratch` for ``n`` sets; nothing is allocated here.
    """
    n = tris.shape[0]
    active = scratch.active
    cand = scratch.candidates
    n_active = 0
    for j in range(n):
        if heights[j] > 0.0:
            active[n_active] = j
            n_active += 1
    if n_active == 0:
        return np.nan
    nc = 0
    lo = np.inf
    hi = -np.inf
    for ia in range(n_active):
        j = active[ia]
        left, peak, right, h = tris[j, 0], tris[j, 1], tris[j, 2], heights[j]
        lo = min(lo, left)
        hi = max(hi, right)
        cand[nc] = left
        cand[nc + 1] = peak
        cand[nc + 2] = right
        cand[nc + 3] = left + h * (peak - left)
        cand[nc + 4] = right - h * (right - peak)
        nc += 5
    pa = scratch.pieces_a
    pb = scratch.pieces_b
    for ia in range(n_active):
        na = _pieces(tris[active[ia]], heights[active[ia]], pa)
        for ib in range(ia + 1, n_active):
            nb = _pieces(tris[active[ib]], heights[active[ib]], pb)
            for u in range(na):
                for w in range(nb):
                    ds = pa[u, 0] - pb[w, 0]
                    if ds != 0.0:
                        y = (pb[w, 1] - pa[u, 1]) / ds
                        if lo < y < hi:
                            cand[nc] = y
                            nc += 1
    # insertion sort: a few dozen points at most
    for i in range(1, nc):
        key = cand[i]
        j = i - 1
        while j >= 0 and cand[j] > key:
            cand[j + 1] = cand[j]
            j -= 1
        cand[j + 1] = key
    area = 0.0
    moment = 0.0
    for i in range(nc - 1):
        a = cand[i]
        b = cand[i + 1]
        width = b - a
        if width <= 0.0:
            continue
        # The aggregate is a single line inside (a, b); sample it away from the ends so a
        # vertical edge at a or b does not matter, then extend the line to the ends.
        f1 = _aggregate(a + width / 3.0, tris, heights)
        f2 = _aggregate(a + 2.0 * width / 3.0, tris, heights)
        slope_third = f2 - f1
        fa = f1 - slope_third
        fb = f2 + slope_third
        area += 0.5 * width * (fa + fb)
        moment += width * (fa * (2.0 * a + b) + fb * (a + 2.0 * b)) / 6.0
    if area <= 0.0:
        return np.nan
    return moment / area


@njit(cache=True)
def clipped_union_centroid(tris: np.ndarray, heights: np.ndarray) -> float:
    """:func:`centroid_with_scratch` with its own scratch arrays (convenient, allocates)."""
    return centroid_with_scratch(tris, heights, new_scratch(tris.shape[0]))


@njit(cache=True, inline="always")
def schedule_input(e: float, e_dot: float, sf1: float) -> float:
    """Normalised scheduling input ``z = clamp((-ė/e)/SF1, -1, 1)`` without ever dividing by ~0.

    If ``|ė| >= SF1·|e|`` (this includes ``e == 0``) the ratio is outside the universe and
    ``z = +1`` when ``-ė·e >= 0``, else ``-1`` (docs/control-law.md section 4).
    """
    num = -e_dot
    if abs(num) >= sf1 * abs(e):
        return 1.0 if num * e >= 0.0 else -1.0
    z = num / (sf1 * e)
    if z > 1.0:
        return 1.0
    if z < -1.0:
        return -1.0
    return z


@njit(cache=True)
def schedule_eval(
    z: float,
    input_sets: np.ndarray,
    lambda_sets: np.ndarray,
    kd_sets: np.ndarray,
    rule_lambda: np.ndarray,
    rule_kd: np.ndarray,
    heights_lambda: np.ndarray,
    heights_kd: np.ndarray,
    scratch_lambda: CentroidScratch,
    scratch_kd: CentroidScratch,
) -> tuple[float, float]:
    """Raw (unscaled) centroids (λ universe, K_D universe) for normalised input ``z``."""
    heights_lambda[:] = 0.0
    heights_kd[:] = 0.0
    for i in range(input_sets.shape[0]):
        mu = _membership(z, input_sets[i, 0], input_sets[i, 1], input_sets[i, 2])
        if mu > 0.0:
            jl = rule_lambda[i]
            jk = rule_kd[i]
            if mu > heights_lambda[jl]:
                heights_lambda[jl] = mu
            if mu > heights_kd[jk]:
                heights_kd[jk] = mu
    return (
        centroid_with_scratch(lambda_sets, heights_lambda, scratch_lambda),
        centroid_with_scratch(kd_sets, heights_kd, scratch_kd),
    )


@njit(cache=True)
def flc_eval(
    e_n: float,
    edot_n: float,
    input_sets: np.ndarray,
    output_sets: np.ndarray,
    rules: np.ndarray,
    heights: np.ndarray,
    scratch: CentroidScratch,
) -> float:
    """Normalised FLC output for normalised inputs (rows of ``rules``: e sets, columns: ė sets)."""
    heights[:] = 0.0
    n_in = input_sets.shape[0]
    for i in range(n_in):
        mu_e = _membership(e_n, input_sets[i, 0], input_sets[i, 1], input_sets[i, 2])
        if mu_e <= 0.0:
            continue
        for j in range(n_in):
            mu_d = _membership(edot_n, input_sets[j, 0], input_sets[j, 1], input_sets[j, 2])
            strength = min(mu_e, mu_d)
            k = rules[i, j]
            if strength > heights[k]:
                heights[k] = strength
    return centroid_with_scratch(output_sets, heights, scratch)


# ---------------------------------------------------------------------------
# Python wrappers


DENSE_TABLE_INTERVALS = 1 << 14


@njit(cache=True, inline="always")
def dense_lookup(z: float, table: np.ndarray) -> float:
    """Linear interpolation in a table of ``len(table)`` equally spaced samples of z in [-1, 1]."""
    n = table.shape[0] - 1
    x = (z + 1.0) * 0.5 * n
    if x <= 0.0:
        return table[0]
    if x >= n:
        return table[n]
    i = int(x)
    f = x - i
    return table[i] + f * (table[i + 1] - table[i])


def triangle_membership(x: float, tri: Triangle) -> float:
    """Membership of ``x`` in triangle ``(left, peak, right)``."""
    return float(_membership(float(x), *tri))


def _tri_array(sets: dict[str, Triangle]) -> np.ndarray:
    return np.array([sets[name] for name in sets], dtype=np.float64).reshape(len(sets), 3)


@dataclass(frozen=True)
class ScheduleFam:
    """Table 1 as arrays: single-input Mamdani for λ and K_D (exact centroid)."""

    sf1_per_s: float
    sf2_lambda: float
    sf2_kd: float
    input_sets: np.ndarray  # (n_in, 3) normalised input universe
    lambda_sets: np.ndarray  # (n_lambda, 3) raw λ universe
    kd_sets: np.ndarray  # (n_kd, 3) raw K_D universe, N s/m
    rule_lambda: np.ndarray  # (n_in,) index into lambda_sets
    rule_kd: np.ndarray  # (n_in,) index into kd_sets
    input_names: tuple[str, ...]

    @classmethod
    def from_calibration(cls, schedule: FuzzySchedule) -> ScheduleFam:
        in_names = tuple(schedule.input_sets)
        lam_names = list(schedule.lambda_sets)
        kd_names = list(schedule.kd_sets)
        return cls(
            sf1_per_s=schedule.SF1_per_s,
            sf2_lambda=schedule.SF2_lambda,
            sf2_kd=schedule.SF2_KD,
            input_sets=_tri_array(schedule.input_sets),
            lambda_sets=_tri_array(schedule.lambda_sets),
            kd_sets=_tri_array(schedule.kd_sets),
            rule_lambda=np.array([lam_names.index(schedule.rules[n][0]) for n in in_names], dtype=np.int64),
            rule_kd=np.array([kd_names.index(schedule.rules[n][1]) for n in in_names], dtype=np.int64),
            input_names=in_names,
        )

    def gains(self, z: float) -> tuple[float, float]:
        """Scaled gains (λ in 1/s, K_D in N s/m) for normalised input ``z`` in [-1, 1]."""
        hl = np.zeros(self.lambda_sets.shape[0])
        hk = np.zeros(self.kd_sets.shape[0])
        z = min(1.0, max(-1.0, float(z)))
        lam, kd = schedule_eval(
            z, self.input_sets, self.lambda_sets, self.kd_sets, self.rule_lambda, self.rule_kd, hl, hk,
            new_scratch(len(hl)), new_scratch(len(hk)),
        )  # fmt: skip
        return self.sf2_lambda * lam, self.sf2_kd * kd

    def gains_many(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`gains` over an array of inputs; returns (λ, K_D) arrays of the same shape."""
        z = np.asarray(z, dtype=np.float64)
        flat = z.ravel()
        lam = np.empty_like(flat)
        kd = np.empty_like(flat)
        for i, zi in enumerate(flat):
            lam[i], kd[i] = self.gains(zi)
        return lam.reshape(z.shape), kd.reshape(z.shape)

    def dense_tables(self, intervals: int = DENSE_TABLE_INTERVALS) -> tuple[np.ndarray, np.ndarray]:
        """Exact raw centroids (λ universe, K_D universe) at ``intervals + 1`` equally spaced z in [-1, 1].

        For fast batch runs: linear interpolation in these tables differs from the exact
        centroid by less than 1e-6 of each output span at the default size (tested).
        """
        z = np.linspace(-1.0, 1.0, intervals + 1)
        lam, kd = self.gains_many(z)
        return lam / self.sf2_lambda, kd / self.sf2_kd

    def input_of(self, e: float, e_dot: float) -> float:
        """Normalised input z for tracking error ``e`` (m) and its rate ``e_dot`` (m/s)."""
        return float(schedule_input(float(e), float(e_dot), self.sf1_per_s))


@dataclass(frozen=True)
class FlcFam:
    """Appendix D as arrays: two-input Mamdani FLC (exact centroid), normalised universes."""

    error_range_m: float
    error_rate_range_m_per_s: float
    force_range_n: float
    input_sets: np.ndarray  # (n_in, 3)
    output_sets: np.ndarray  # (n_out, 3)
    rules: np.ndarray  # (n_in, n_in) index into output_sets

    @classmethod
    def from_calibration(cls, flc: FlcParams) -> FlcFam:
        out_names = list(flc.output_sets)
        rules = np.array([[out_names.index(name) for name in row] for row in flc.rules], dtype=np.int64)
        return cls(
            error_range_m=flc.error_range_m,
            error_rate_range_m_per_s=flc.error_rate_range_m_per_s,
            force_range_n=flc.force_range_n,
            input_sets=_tri_array(flc.input_sets),
            output_sets=_tri_array(flc.output_sets),
            rules=rules,
        )

    def force(self, e_m: float, e_dot_m_s: float) -> float:
        """Crisp FLC force (N) for tracking error ``e_m`` and its rate (inputs clamped to the universe)."""
        e_n = min(1.0, max(-1.0, e_m / self.error_range_m))
        d_n = min(1.0, max(-1.0, e_dot_m_s / self.error_rate_range_m_per_s))
        heights = np.zeros(self.output_sets.shape[0])
        scratch = new_scratch(len(heights))
        return self.force_range_n * flc_eval(e_n, d_n, self.input_sets, self.output_sets, self.rules, heights, scratch)
