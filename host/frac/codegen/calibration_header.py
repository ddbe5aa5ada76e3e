"""Integer constants of the fixed-point FRAC law from a calibration, and the generated C files.

:func:`law_constants` turns a :class:`~frac.calibration.Calibration` into the integers of the
C struct ``frac_params`` (firmware/include/frac_law.h), each in the format docs/fixed-point.md
("Parameters") gives it. The same function serves the generator (``frac_default_params`` in
firmware/generated/frac_calibration.{c,h}) and the SIL binding (:mod:`frac.firmware`), which
builds the struct at run time so that a user's TOML runs in SIL without regenerating.

Rounding: every constant is ``floor(x * 2^F + 1/2)`` of the exact binary value of the double
``x`` (round half up, the library's one rule), computed with :class:`fractions.Fraction`.

Usage::

    python -m frac.codegen.calibration_header            # (re)write firmware/generated/frac_calibration.*
    python -m frac.codegen.calibration_header --check    # exit 1 if they are stale
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, fields
from fractions import Fraction
from pathlib import Path

from frac import can_contract as cc
from frac.calibration import DEFAULT_CALIBRATION_PATH, Calibration, load_calibration
from frac.codegen import REPO_ROOT
from frac.controllers.reference import filter_coefficient
from frac.corners import CORNERS

GENERATOR = "python -m frac.codegen.calibration_header"
OUT_DIR = REPO_ROOT / "firmware" / "generated"
HEADER_NAME = "frac_calibration.h"
SOURCE_NAME = "frac_calibration.c"

#: frac_params.version (FRAC_PARAMS_VERSION) and the ABI version of firmware/include/frac_law.h
PARAMS_VERSION = 0x46524101
ABI_VERSION = 1


def _force_raw_max_n() -> int:
    """The DBC's declared actuator range, N (ActuatorCmd.Force*, 1 N per LSB): FRAC_FORCE_RAW_MAX of frac_law.h."""
    message = cc.load_database().get_message_by_name(cc.ACTUATOR_MESSAGE)
    maxima = {message.get_signal_by_name(f"Force{c}").maximum for c in CORNERS}
    if len(maxima) != 1 or None in maxima:
        raise cc.CanContractError("ActuatorCmd.ForceFL..ForceRR must declare one and the same maximum")
    return int(maxima.pop())  # type: ignore[arg-type]


#: the DBC's declared actuator range (FRAC_FORCE_RAW_MAX, checked at load of the SIL library), N
FORCE_RAW_MAX_N = _force_raw_max_n()

#: Fraction bits of the law's formats: the FRAC_F_* macros of frac_law.h (checked at load by the binding).
F = {
    "FRAC_F_DELTA": 31,
    "FRAC_F_RATE": 27,
    "FRAC_F_QV": 29,
    "FRAC_F_XT": 28,
    "FRAC_F_ACC": 24,
    "FRAC_F_SIGMA": 26,
    "FRAC_F_NORM": 23,
    "FRAC_F_M": 49,
    "FRAC_F_Z": 30,
    "FRAC_F_N": 16,
    "FRAC_F_KD": 14,
    "FRAC_F_K0": 12,
    "FRAC_F_DT": 36,
    "FRAC_F_BETA": 31,
    "FRAC_F_U": 32,
}

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


class FirmwareParamError(ValueError):
    """A calibration value the fixed-point law cannot represent; the message is one line naming the key."""


def qname(frac_bits: int, width: int = 32) -> str:
    """``QI.F`` name of a ``width``-bit format with ``frac_bits`` fraction bits (sign bit counted in I)."""
    return f"Q{width - frac_bits}.{frac_bits}"


def to_fixed(value: float, frac_bits: int) -> int:
    """``floor(value * 2^frac_bits + 1/2)`` exactly (round half up of the double's binary value)."""
    return math.floor(Fraction(value) * (2**frac_bits) + Fraction(1, 2))


def _fixed32(key: str, value: float, frac_bits: int, *, lo: float | None = None, hi: float | None = None) -> int:
    """A constant as an int32 with ``frac_bits`` fraction bits; one-line error naming ``key`` if it does not fit."""
    q = to_fixed(value, frac_bits)
    fmt = qname(frac_bits)
    if not INT32_MIN <= q <= INT32_MAX:
        bound = 2.0 ** (31 - frac_bits)
        raise FirmwareParamError(f"{key} = {value:g} does not fit {fmt} (|x| < {bound:g})")
    if lo is not None and value < lo:
        raise FirmwareParamError(f"{key} = {value:g} must be >= {lo:g} for the fixed-point law")
    if hi is not None and value > hi:
        raise FirmwareParamError(f"{key} = {value:g} must be <= {hi:g} for the fixed-point law")
    return q


@dataclass(frozen=True)
class LawConstants:
    """The integer fields of ``frac_params`` except the version and the two table pointers.

    Field order and names are those of the C struct (firmware/include/frac_law.h).
    """

    beta: int  # Q1.31
    tau: int  # Q4.28 s
    inv_tau: int  # Q8.24 1/s
    sf1: int  # Q16.16 1/s
    constant_lambda: int  # Q8.24 1/s
    constant_kd: int  # Q18.14 N s/m
    eps_d: int  # Q6.26 m/s
    inv_eps_d: int  # Q16.16 s/m
    inv_eps_p: int  # Q16.16
    period: int  # s
    t_alpha1: int
    t_leak: int
    gamma: int  # Q16.16 1/m
    psi2_over_gamma: int  # Q16.16 N
    b1: int  # Q16.16 N s/m
    rho_hat_initial: int  # Q6.26
    rho_hat_max: int  # Q6.26
    s_max: int  # Q6.26 m
    force_limit: int  # Q16.16 N
    k0: tuple[int, int, int, int]  # Q20.12 N/m
    c0: tuple[int, int, int, int]  # Q20.12 N s/m
    m0: tuple[int, int, int, int]  # Q16.16 kg
    eps_p: int  # int64, 2^-49 (n sigma's format)

    def as_dict(self) -> dict[str, int | tuple[int, int, int, int]]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: physical meaning of each constant (for the generated comments and the docs): (expression, unit)
DESCRIPTIONS: dict[str, tuple[str, str]] = {
    "beta": ("beta = 1 - exp(-T/tau0)", ""),
    "tau": ("tau0", "s"),
    "inv_tau": ("1/tau0", "1/s"),
    "sf1": ("SF1", "1/s"),
    "constant_lambda": ("lambda (constant-gains mode)", "1/s"),
    "constant_kd": ("K_D (constant-gains mode)", "N s/m"),
    "eps_d": ("eps_d", "m/s"),
    "inv_eps_d": ("1/eps_d", "s/m"),
    "inv_eps_p": ("1/eps_p", ""),
    "period": ("T", "s"),
    "t_alpha1": ("T alpha1", ""),
    "t_leak": ("T leakage", ""),
    "gamma": ("gamma", "1/m"),
    "psi2_over_gamma": ("psi^2/gamma", "N"),
    "b1": ("B1", "N s/m"),
    "rho_hat_initial": ("rho_hat(0)", ""),
    "rho_hat_max": ("rho_hat_max", ""),
    "s_max": ("S_max", "m"),
    "force_limit": ("F_max", "N"),
    "k0": ("K0", "N/m"),
    "c0": ("C0", "N s/m"),
    "m0": ("M0", "kg"),
    "eps_p": ("eps_p", ""),
}

#: fraction bits of each constant
CONSTANT_BITS: dict[str, int] = {
    "beta": F["FRAC_F_BETA"],
    "tau": F["FRAC_F_XT"],
    "inv_tau": F["FRAC_F_ACC"],
    "sf1": F["FRAC_F_N"],
    "constant_lambda": F["FRAC_F_ACC"],
    "constant_kd": F["FRAC_F_KD"],
    "eps_d": F["FRAC_F_SIGMA"],
    "inv_eps_d": F["FRAC_F_N"],
    "inv_eps_p": F["FRAC_F_N"],
    "period": F["FRAC_F_DT"],
    "t_alpha1": F["FRAC_F_DT"],
    "t_leak": F["FRAC_F_DT"],
    "gamma": F["FRAC_F_N"],
    "psi2_over_gamma": F["FRAC_F_N"],
    "b1": F["FRAC_F_N"],
    "rho_hat_initial": F["FRAC_F_SIGMA"],
    "rho_hat_max": F["FRAC_F_SIGMA"],
    "s_max": F["FRAC_F_SIGMA"],
    "force_limit": F["FRAC_F_N"],
    "k0": F["FRAC_F_K0"],
    "c0": F["FRAC_F_K0"],
    "m0": F["FRAC_F_N"],
    "eps_p": F["FRAC_F_M"],
}


def _corners(key: str, values: tuple[float, float, float, float], frac_bits: int) -> tuple[int, int, int, int]:
    q = [_fixed32(f"{key}[{i}]", v, frac_bits, lo=0.0) for i, v in enumerate(values)]
    return (q[0], q[1], q[2], q[3])


def law_constants(cal: Calibration) -> LawConstants:
    """Integer constants of ``frac_params`` for ``cal`` (raises :class:`FirmwareParamError`)."""
    g = cal.frac
    T = cal.timing.control_period_s
    tau = g.reference_time_constant_s
    f_max = cal.actuator.force_limit_n
    if f_max != math.floor(f_max) or not 0 < f_max <= FORCE_RAW_MAX_N:
        raise FirmwareParamError(
            f"actuator.force_limit_n = {f_max:g} must be a whole number of newtons in (0, {FORCE_RAW_MAX_N}] "
            "(the actuator frame carries integer N up to the DBC's range)"
        )
    if not g.eps_p < 1.0:
        raise FirmwareParamError(f"frac.eps_p = {g.eps_p:g} must be < 1 for the fixed-point law")
    if any(m <= 0 for m in g.nominal_mass_kg):
        raise FirmwareParamError("frac.nominal_mass_kg must be > 0 at every corner")
    dt = F["FRAC_F_DT"]
    period = _fixed32("timing.control_rate_hz (as T)", T, dt)
    t_alpha1 = _fixed32("frac.alpha1 (as T*alpha1)", T * g.alpha1, dt)
    t_leak = _fixed32("frac.rho_hat_leakage_per_s (as T*leakage)", T * g.rho_hat_leakage_per_s, dt)
    if period <= 0:
        raise FirmwareParamError(f"timing.control_rate_hz = {cal.timing.control_rate_hz:g} gives T below 2^-36 s")
    gamma_q = _fixed32("frac.gamma", g.gamma, F["FRAC_F_N"])
    if gamma_q <= 0:
        raise FirmwareParamError(f"frac.gamma = {g.gamma:g} is below the Q16.16 resolution")
    if g.gamma * g.sigma_integral_max_m >= 32768.0:
        product = g.gamma * g.sigma_integral_max_m
        raise FirmwareParamError(f"frac.gamma * frac.sigma_integral_max_m = {product:g} must be < 32768 "
                                 "(exp argument, Q16.16)")  # fmt: skip
    eps_d = _fixed32("frac.eps_d", g.eps_d, F["FRAC_F_SIGMA"])
    if eps_d <= 0:
        raise FirmwareParamError(f"frac.eps_d = {g.eps_d:g} is below the Q6.26 resolution")
    beta = _fixed32(f"beta = 1 - exp(-T/tau0) (T = {T:g} s, frac.reference_time_constant_s = {tau:g} s)",
                    filter_coefficient(T, tau), F["FRAC_F_BETA"])  # fmt: skip
    if beta <= 0:
        raise FirmwareParamError(f"frac.reference_time_constant_s = {tau:g} s is too long for T = {T:g} s: "
                                 "beta = 1 - exp(-T/tau0) is below the Q1.31 resolution")  # fmt: skip
    constants = LawConstants(
        beta=beta,
        tau=_fixed32("frac.reference_time_constant_s", tau, F["FRAC_F_XT"]),
        inv_tau=_fixed32("1/frac.reference_time_constant_s", 1.0 / tau, F["FRAC_F_ACC"]),
        sf1=_fixed32("frac.schedule.SF1_per_s", g.schedule.SF1_per_s, F["FRAC_F_N"], lo=0.0),
        constant_lambda=_fixed32("frac.constant_lambda_per_s", g.constant_lambda_per_s, F["FRAC_F_ACC"], lo=0.0),
        constant_kd=_fixed32("frac.constant_kd_n_s_per_m", g.constant_kd_n_s_per_m, F["FRAC_F_KD"], lo=0.0),
        eps_d=eps_d,
        inv_eps_d=_fixed32("1/frac.eps_d", 1.0 / g.eps_d, F["FRAC_F_N"]),
        inv_eps_p=_fixed32("1/frac.eps_p", 1.0 / g.eps_p, F["FRAC_F_N"]),
        period=period,
        t_alpha1=t_alpha1,
        t_leak=t_leak,
        gamma=gamma_q,
        psi2_over_gamma=_fixed32(
            f"frac.psi^2/frac.gamma (psi = {g.psi:g}, gamma = {g.gamma:g})", g.psi * g.psi / g.gamma, F["FRAC_F_N"]
        ),
        b1=_fixed32("frac.B1", g.B1, F["FRAC_F_N"]),
        rho_hat_initial=_fixed32("frac.rho_hat_initial", g.rho_hat_initial, F["FRAC_F_SIGMA"], lo=0.0),
        rho_hat_max=_fixed32("frac.rho_hat_max", g.rho_hat_max, F["FRAC_F_SIGMA"], lo=0.0),
        s_max=_fixed32("frac.sigma_integral_max_m", g.sigma_integral_max_m, F["FRAC_F_SIGMA"]),
        force_limit=_fixed32("actuator.force_limit_n", f_max, F["FRAC_F_N"]),
        k0=_corners("frac.nominal_stiffness_n_per_m", g.nominal_stiffness_n_per_m, F["FRAC_F_K0"]),
        c0=_corners("frac.nominal_damping_n_s_per_m", g.nominal_damping_n_s_per_m, F["FRAC_F_K0"]),
        m0=_corners("frac.nominal_mass_kg", g.nominal_mass_kg, F["FRAC_F_N"]),
        eps_p=to_fixed(g.eps_p, F["FRAC_F_M"]),
    )
    if constants.s_max <= 0 or constants.eps_p <= 0:
        raise FirmwareParamError("frac.sigma_integral_max_m and frac.eps_p must be above their format's resolution")
    return constants


def physical_value(name: str, value: int) -> float:
    """The real number an integer constant stands for (for comments and tests)."""
    return value / 2.0 ** CONSTANT_BITS[name]


# --------------------------------------------------------------------------- rendering


def _source_label(cal: Calibration) -> str:
    path = Path(cal.source) if cal.source else DEFAULT_CALIBRATION_PATH
    try:
        return str(path.resolve().relative_to(REPO_ROOT))
    except ValueError:
        return path.name


def first_line(cal: Calibration, generator: str = GENERATOR) -> str:
    """The first line of every generated file: generator and source, no timestamp."""
    return (
        f"/* Generated by {generator} from {_source_label(cal)}. "
        "Do not edit: change the calibration and rerun python -m frac.codegen. */\n"
    )


def render_header(cal: Calibration) -> str:
    return first_line(cal) + "\n".join(
        [
            "/**",
            f" * @file {HEADER_NAME}",
            " * @brief The default calibration as the integer parameters of the fixed-point law.",
            " *",
            " * Every value is computed in Python from the calibration TOML (round half up into the format",
            " * of docs/fixed-point.md, \"Parameters\"); see frac_calibration.c for the physical values.",
            " */",
            "#ifndef FRAC_CALIBRATION_H",
            "#define FRAC_CALIBRATION_H",
            "",
            '#include "frac_law.h"',
            "",
            "#ifdef __cplusplus",
            'extern "C" {',
            "#endif",
            "",
            "/** Parameters of the default calibration (FAM tables: frac_fam_tables.h). */",
            "extern const frac_params frac_default_params;",
            "",
            "#ifdef __cplusplus",
            "}",
            "#endif",
            "",
            "#endif /* FRAC_CALIBRATION_H */",
            "",
        ]
    )


def _comment(name: str, value: int) -> str:
    expr, unit = DESCRIPTIONS[name]
    bits = CONSTANT_BITS[name]
    fmt = "int64, 2^-49" if name == "eps_p" else qname(bits)
    phys = value / 2.0**bits
    unit_text = f" {unit}" if unit else ""
    return f"/* {expr} = {phys:.12g}{unit_text}, {fmt} */"


def render_source(cal: Calibration) -> str:
    c = law_constants(cal)
    lines = [
        "/**",
        f" * @file {SOURCE_NAME}",
        " * @brief frac_default_params: the default calibration's integer constants.",
        " */",
        '#include "frac_calibration.h"',
        '#include "frac_fam_tables.h"',
        "",
        "const frac_params frac_default_params = {",
        "    .version = FRAC_PARAMS_VERSION,",
    ]
    for name, value in c.as_dict().items():
        if isinstance(value, tuple):
            items = ", ".join(str(v) for v in value)
            lines.append(f"    .{name} = {{ {items} }}, {_comment(name, value[0])[:-3]} (FL) */")
        elif name == "eps_p":
            lines.append(f"    .{name} = INT64_C({value}), {_comment(name, value)}")
        else:
            lines.append(f"    .{name} = {value}, {_comment(name, value)}")
    lines += [
        "    .fam_lambda = frac_fam_lambda,",
        "    .fam_kd = frac_fam_kd,",
        "};",
        "",
    ]
    return first_line(cal) + "\n".join(lines)


def outputs(cal: Calibration | None = None, out_dir: Path = OUT_DIR) -> dict[Path, str]:
    """Generated files (path -> text) for ``cal`` (default: the packaged calibration)."""
    cal = cal if cal is not None else load_calibration()
    return {out_dir / HEADER_NAME: render_header(cal), out_dir / SOURCE_NAME: render_source(cal)}


def stale(files: dict[Path, str]) -> list[str]:
    """Paths (relative to the repository) whose committed text differs from ``files``."""
    out = []
    for path, text in files.items():
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            out.append(str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path))
    return out


def write(files: dict[Path, str]) -> list[Path]:
    """Write the files whose text changed (unchanged files keep their mtime); return the written paths."""
    written = []
    for path, text in files.items():
        if path.is_file() and path.read_text(encoding="utf-8") == text:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8", newline="\n")
        written.append(path)
    return written


def check_or_write(files: dict[Path, str], *, check: bool) -> int:
    """The tail of every generator's main: ``--check`` reports stale files (exit 1), else write them."""
    if check:
        bad = stale(files)
        if bad:
            print(f"stale generated file(s): {', '.join(bad)}; run python -m frac.codegen", file=sys.stderr)
            return 1
        return 0
    for path in write(files):
        print(f"wrote {path.relative_to(REPO_ROOT)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if the committed files are out of date")
    args = parser.parse_args(argv)
    try:
        files = outputs()
    except FirmwareParamError as exc:
        print(f"{GENERATOR}: {exc}", file=sys.stderr)
        return 1
    return check_or_write(files, check=args.check)


if __name__ == "__main__":
    raise SystemExit(main())
