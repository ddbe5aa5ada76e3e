"""What ``frac tune`` searches: the law's calibration parameters, their bounds, and the calibration keys they set.

Seven parameters (docs/tuning.md §1), each a plain number with a unit:

========== ======================================= ============== ==========================================
name       meaning                                 default bounds calibration key(s)
========== ======================================= ============== ==========================================
tau0       reference time constant τ0, s           0.1 … 2.0      frac.reference_time_constant_s
lambda     λ at the schedule's centre, 1/s         0.5 … 40       frac.schedule.SF2_lambda = λ / λ_c,
                                                                  frac.constant_lambda_per_s = λ
kd         K_D at the schedule's centre, N s/m     10 … 5000      frac.schedule.SF2_KD = K_D / K_D,c,
                                                                  frac.constant_kd_n_s_per_m = K_D
k0_share   K0 / vehicle spring k_i                 0 … 1.2        frac.nominal_stiffness_n_per_m
c0_share   C0 / vehicle damper c_i (body band)     0 … 1.3        frac.nominal_damping_n_s_per_m
c0_hi      C0_hi / c_i (above the split)           0 … 1.5        frac.nominal_damping_above_split_n_s_per_m
split_hz   damping split f_c, Hz                   1 … 40         frac.damping_split_hz
========== ======================================= ============== ==========================================

λ_c and K_D,c are the raw centroids the schedule gives at its centre, |z| = 1/2, where rules NS
and PS fire alone (Table 1: sets B and S, 150 and 1200 in the shipped sets): the SF2 scale
factors move the whole schedule, and the search values are its gains there. A fixed
``split_hz = 0`` means no split; then the law uses C0_hi on the whole deflection rate (b stays
0) and ``c0_share`` is meaningless: it is dropped and C0 written equal to C0_hi, as the
calibration requires.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frac.calibration import Calibration
from frac.fam import ScheduleFam
from frac.tune.errors import TuneError


@dataclass(frozen=True)
class Parameter:
    name: str
    unit: str
    lower: float
    upper: float
    help: str
    #: the smallest value the calibration accepts (strictly above it when ``positive``)
    minimum: float = 0.0
    positive: bool = False


PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in (
        Parameter("tau0", "s", 0.1, 2.0, "reference time constant τ0", positive=True),
        Parameter("lambda", "1/s", 0.5, 40.0, "λ at the schedule's centre (sets SF2_lambda)", positive=True),
        Parameter("kd", "N s/m", 10.0, 5000.0, "K_D at the schedule's centre (sets SF2_KD)", positive=True),
        Parameter("k0_share", "1", 0.0, 1.2, "nominal stiffness K0 as a share of the vehicle spring"),
        Parameter("c0_share", "1", 0.0, 1.3, "nominal damping C0 (body band) as a share of the vehicle damper"),
        Parameter("c0_hi", "1", 0.0, 1.5, "nominal damping above the split C0_hi as a share of the vehicle damper"),
        Parameter("split_hz", "Hz", 1.0, 40.0, "damping split f_c (0 = no split)"),
    )
}
NAMES = tuple(PARAMETERS)


@dataclass(frozen=True)
class LawPoint:
    """One calibration of the law as the seven numbers of :data:`PARAMETERS`."""

    tau0: float
    lam: float
    kd: float
    k0_share: float
    c0_share: float
    c0_hi: float
    split_hz: float

    def as_dict(self) -> dict[str, float]:
        return {"tau0": self.tau0, "lambda": self.lam, "kd": self.kd, "k0_share": self.k0_share,
                "c0_share": self.c0_share, "c0_hi": self.c0_hi, "split_hz": self.split_hz}  # fmt: skip

    @classmethod
    def from_dict(cls, values: Mapping[str, float]) -> LawPoint:
        v = dict(values)
        if v["split_hz"] == 0.0:
            v["c0_share"] = v["c0_hi"]  # no split: C0 = C0_hi (the calibration requires it)
        return cls(v["tau0"], v["lambda"], v["kd"], v["k0_share"], v["c0_share"], v["c0_hi"], v["split_hz"])


def schedule_centre(cal: Calibration) -> tuple[float, float]:
    """Raw (λ, K_D) centroids of the schedule at z = 1/2 (rule PS alone), before the SF2 factors."""
    fam = ScheduleFam.from_calibration(cal.frac.schedule)
    lam, kd = fam.gains(0.5)
    return lam / fam.sf2_lambda, kd / fam.sf2_kd


def _share(values: Sequence[float], vehicle: Sequence[float]) -> float:
    """The one share ``values / vehicle`` of every corner (error if the corners differ)."""
    shares = [v / w for v, w in zip(values, vehicle, strict=True)]
    if max(shares) - min(shares) > 1e-5 * max(1.0, max(abs(s) for s in shares)):  # 6 written digits
        raise TuneError(f"the base calibration's per-corner values {list(values)} are not one share of the "
                        f"vehicle's {list(vehicle)}: fix the parameter with --fix or edit the base file")  # fmt: skip
    return shares[0]


def point_of_calibration(cal: Calibration, mode: str = "fuzzy") -> LawPoint:
    """The law of ``cal`` as a :class:`LawPoint`: λ, K_D at the schedule's centre (``mode="fuzzy"``) or the
    constant gains (``mode="constant-gains"``)."""
    g, v = cal.frac, cal.vehicle
    if mode == "constant-gains":
        lam, kd = g.constant_lambda_per_s, g.constant_kd_n_s_per_m
    else:
        lam_c, kd_c = schedule_centre(cal)
        lam, kd = g.schedule.SF2_lambda * lam_c, g.schedule.SF2_KD * kd_c
    return LawPoint(
        tau0=g.reference_time_constant_s,
        lam=lam,
        kd=kd,
        k0_share=_share(g.nominal_stiffness_n_per_m, v.stiffness_n_per_m),
        c0_share=_share(g.nominal_damping_n_s_per_m, v.damping_n_s_per_m),
        c0_hi=_share(g.nominal_damping_above_split_n_s_per_m, v.damping_n_s_per_m),
        split_hz=g.damping_split_hz,
    )


@dataclass(frozen=True)
class SearchSpace:
    """Which parameters are free (with bounds) and the values of the fixed ones."""

    free: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    fixed: dict[str, float]

    def point(self, x: Sequence[float] | NDArray[np.float64]) -> LawPoint:
        return LawPoint.from_dict({**self.fixed, **dict(zip(self.free, (float(v) for v in x), strict=True))})

    def as_dict(self) -> dict[str, object]:
        return {"free": {n: {"lower": lo, "upper": hi, "unit": PARAMETERS[n].unit}
                         for n, (lo, hi) in zip(self.free, self.bounds, strict=True)},
                "fixed": self.fixed}  # fmt: skip


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TuneError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise TuneError(f"{what}: {text!r} is not finite")
    return value


def _name(text: str, what: str) -> str:
    name = text.strip()
    if name not in PARAMETERS:
        raise TuneError(f"{what}: unknown parameter {name!r}; choose from {', '.join(NAMES)}")
    return name


def _check_value(name: str, value: float, what: str) -> None:
    p = PARAMETERS[name]
    if value < p.minimum or (p.positive and value <= p.minimum):
        raise TuneError(f"{what}: {name} must be {'>' if p.positive else '>='} {p.minimum:g} {p.unit}, got {value:g}")


def search_space(base: LawPoint, free: str | None, fix: Sequence[str], bounds: Sequence[str]) -> SearchSpace:
    """The space from the options: ``free`` "a,b,c" (default: every parameter not fixed), ``fix``
    ["NAME=VALUE", ...] (NAME=base takes the base calibration's value), ``bounds`` ["NAME=LO:HI", ...]."""
    fixed: dict[str, float] = {}
    for item in fix:
        name, sep, value = item.partition("=")
        if not sep:
            raise TuneError(f"--fix takes NAME=VALUE (or NAME=base), got {item!r}")
        name = _name(name, "--fix")
        fixed[name] = base.as_dict()[name] if value.strip() == "base" else _number(value, f"--fix {name}")
        if not (name == "split_hz" and fixed[name] == 0.0):
            _check_value(name, fixed[name], f"--fix {name}")
    if free is None:
        names = [n for n in NAMES if n not in fixed]
    else:
        names = [_name(n, "--free") for n in free.split(",") if n.strip()]
        both = [n for n in names if n in fixed]
        if both:
            raise TuneError(f"{both[0]} is both --free and --fix")
        fixed.update({n: base.as_dict()[n] for n in NAMES if n not in names and n not in fixed})
    if fixed.get("split_hz") == 0.0 and "c0_share" in names:
        names.remove("c0_share")  # no split: the law does not use C0 (docstring)
        fixed["c0_share"] = fixed.get("c0_hi", base.c0_hi)
    limits = {n: (PARAMETERS[n].lower, PARAMETERS[n].upper) for n in names}
    for item in bounds:
        name, sep, span = item.partition("=")
        lo_text, colon, hi_text = span.partition(":")
        if not sep or not colon:
            raise TuneError(f"--bounds takes NAME=LOWER:UPPER, got {item!r}")
        name = _name(name, "--bounds")
        if name not in limits:
            raise TuneError(f"--bounds {name}: the parameter is not free")
        lo, hi = _number(lo_text, f"--bounds {name}"), _number(hi_text, f"--bounds {name}")
        if not lo < hi:
            raise TuneError(f"--bounds {name}: need LOWER < UPPER, got {lo:g}:{hi:g}")
        _check_value(name, lo, f"--bounds {name}")
        limits[name] = (lo, hi)
    return SearchSpace(tuple(names), tuple(limits[n] for n in names), fixed)
