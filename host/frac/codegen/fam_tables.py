"""The fuzzy schedule (Table 1) as the C law's lookup tables: firmware/generated/frac_fam_tables.{c,h}.

The firmware never runs the Mamdani inference. This generator samples the exact centroid of
:class:`frac.fam.ScheduleFam` (piecewise-linear integration, no sampled universe) at the
``2^FAM_INDEX_BITS + 1`` nodes ``z_k = -1 + 2k / 2^FAM_INDEX_BITS`` and rounds (half up)
λ(z_k) into Q8.24 1/s and K_D(z_k) into Q18.14 N s/m. The C code interpolates linearly
between nodes (``frac_fam_lookup``). With 8 index bits the interpolation error against the
exact inference is 0.006 % of each output's span (tests/python/test_fixed_vs_float.py measures it).

Usage::

    python -m frac.codegen.fam_tables            # (re)write the two files
    python -m frac.codegen.fam_tables --check    # exit 1 if they are stale
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frac.calibration import Calibration, load_calibration
from frac.codegen import REPO_ROOT
from frac.codegen.calibration_header import F, FirmwareParamError, check_or_write, first_line, qname, to_fixed
from frac.fam import ScheduleFam

GENERATOR = "python -m frac.codegen.fam_tables"
OUT_DIR = REPO_ROOT / "firmware" / "generated"
HEADER_NAME = "frac_fam_tables.h"
SOURCE_NAME = "frac_fam_tables.c"

#: FRAC_FAM_INDEX_BITS of frac_law.h: 2^8 intervals, 257 nodes
FAM_INDEX_BITS = 8
FAM_POINTS = (1 << FAM_INDEX_BITS) + 1
LAMBDA_BITS = F["FRAC_F_ACC"]  # Q8.24 1/s
KD_BITS = F["FRAC_F_KD"]  # Q18.14 N s/m


def fam_nodes() -> np.ndarray:
    """The table nodes z_k, exactly representable doubles, shape ``(FAM_POINTS,)``."""
    return -1.0 + 2.0 * np.arange(FAM_POINTS) / (1 << FAM_INDEX_BITS)


@dataclass(frozen=True)
class FamTables:
    """λ(z_k) in Q8.24 1/s and K_D(z_k) in Q18.14 N s/m at the nodes :func:`fam_nodes`."""

    lambda_q24: tuple[int, ...]
    kd_q14: tuple[int, ...]


def fam_tables(cal: Calibration) -> FamTables:
    """Sample the exact Table 1 inference of ``cal`` at the nodes and round into the table formats."""
    fam = ScheduleFam.from_calibration(cal.frac.schedule)
    lam: list[int] = []
    kd: list[int] = []
    for z in fam_nodes():
        lam_z, kd_z = fam.gains(float(z))
        if not (np.isfinite(lam_z) and np.isfinite(kd_z)):
            raise FirmwareParamError(f"frac.schedule: no rule fires at z = {z:g}; the input sets must cover [-1, 1]")
        lam.append(to_fixed(lam_z, LAMBDA_BITS))
        kd.append(to_fixed(kd_z, KD_BITS))
    for name, values, bits, sets, scale in (("lambda", lam, LAMBDA_BITS, "lambda_sets", "SF2_lambda"),
                                            ("K_D", kd, KD_BITS, "kd_sets", "SF2_KD")):  # fmt: skip
        if min(values) < 0 or max(values) > 2**31 - 1:
            worst = max(values, key=abs) / 2.0**bits
            raise FirmwareParamError(
                f"frac.schedule.{sets} x frac.schedule.{scale} gives {name} = {worst:g}, outside {qname(bits)} "
                f"of the fixed-point law (0 <= {name} < {2.0 ** (31 - bits):g})"
            )
    return FamTables(tuple(lam), tuple(kd))


def _array(name: str, values: tuple[int, ...], comment: str) -> list[str]:
    lines = [f"/* {comment} */", f"const int32_t {name}[FRAC_FAM_POINTS] = {{"]
    for i in range(0, len(values), 6):
        lines.append("    " + ", ".join(f"{v}" for v in values[i : i + 6]) + ",")
    lines.append("};")
    return lines


def render_header(cal: Calibration) -> str:
    return first_line(cal, GENERATOR) + "\n".join(
        [
            "/**",
            f" * @file {HEADER_NAME}",
            " * @brief Table 1 gain schedule sampled at z_k = -1 + 2k/256, k = 0..256 (exact Mamdani centroid).",
            " *",
            " * frac_fam_lambda: lambda(z_k), Q8.24 1/s; frac_fam_kd: K_D(z_k), Q18.14 N s/m.",
            " * Looked up by frac_fam_lookup (linear interpolation, clamped at both ends).",
            " */",
            "#ifndef FRAC_FAM_TABLES_H",
            "#define FRAC_FAM_TABLES_H",
            "",
            "#include <stdint.h>",
            "",
            '#include "frac_law.h"',
            "",
            f"#if FRAC_FAM_POINTS != {FAM_POINTS}u",
            "#error \"frac_fam_tables.h was generated for another FRAC_FAM_INDEX_BITS; rerun python -m frac.codegen\"",
            "#endif",
            "",
            "#ifdef __cplusplus",
            'extern "C" {',
            "#endif",
            "",
            "extern const int32_t frac_fam_lambda[FRAC_FAM_POINTS]; /**< lambda(z_k), Q8.24 1/s */",
            "extern const int32_t frac_fam_kd[FRAC_FAM_POINTS];     /**< K_D(z_k), Q18.14 N s/m */",
            "",
            "#ifdef __cplusplus",
            "}",
            "#endif",
            "",
            "#endif /* FRAC_FAM_TABLES_H */",
            "",
        ]
    )


def render_source(cal: Calibration) -> str:
    t = fam_tables(cal)
    s = cal.frac.schedule
    lines = [
        "/**",
        f" * @file {SOURCE_NAME}",
        f" * @brief Table 1 schedule: SF1 = {s.SF1_per_s:g} 1/s, SF2_lambda = {s.SF2_lambda:g}, SF2_KD = {s.SF2_KD:g}.",
        " */",
        '#include "frac_fam_tables.h"',
        "",
        *_array(
            "frac_fam_lambda",
            t.lambda_q24,
            f"lambda(z_k) in Q8.24 1/s: {t.lambda_q24[0] / 2**LAMBDA_BITS:g} at z = -1, "
            f"{t.lambda_q24[FAM_POINTS // 2] / 2**LAMBDA_BITS:g} at z = 0, "
            f"{t.lambda_q24[-1] / 2**LAMBDA_BITS:g} at z = 1",
        ),
        "",
        *_array(
            "frac_fam_kd",
            t.kd_q14,
            f"K_D(z_k) in Q18.14 N s/m: {t.kd_q14[0] / 2**KD_BITS:g} at z = -1, "
            f"{t.kd_q14[FAM_POINTS // 2] / 2**KD_BITS:g} at z = 0, {t.kd_q14[-1] / 2**KD_BITS:g} at z = 1",
        ),
        "",
    ]
    return first_line(cal, GENERATOR) + "\n".join(lines)


def outputs(cal: Calibration | None = None, out_dir: Path = OUT_DIR) -> dict[Path, str]:
    """Generated files (path -> text) for ``cal`` (default: the packaged calibration)."""
    cal = cal if cal is not None else load_calibration()
    return {out_dir / HEADER_NAME: render_header(cal), out_dir / SOURCE_NAME: render_source(cal)}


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
