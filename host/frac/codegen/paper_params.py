"""tests/vectors/frac_paper_params.{c,h}: the paper's law (``comfort.toml``) as C parameters.

The C unit tests of the law (tests/c/test_law.c) check hand calculations and Table 1 nodes that
belong to the paper's parameters (λ = 5 … 10 1/s, K_D = 800 … 1600 N s/m, τ0 = 0.3 s, K0 = k,
C0 = c, no damping split). They run on these parameters, so a new default calibration changes no
hand calculation; the default is held by the closed-loop target vectors and the Python tests.
Written by ``python -m frac.codegen`` (proven fresh by ``--check``) with the generators of
firmware/generated/ (the same integers the SIL binding builds at run time).
"""

from __future__ import annotations

from pathlib import Path

from frac.calibration import Calibration, load_calibration
from frac.codegen import REPO_ROOT
from frac.codegen.calibration_header import first_line, params_initializer
from frac.codegen.fam_tables import table_arrays

GENERATOR = "frac.codegen.paper_params"
OUT_DIR = REPO_ROOT / "tests" / "vectors"
HEADER_NAME = "frac_paper_params.h"
SOURCE_NAME = "frac_paper_params.c"


def render_header(cal: Calibration) -> str:
    return first_line(cal, GENERATOR) + "\n".join(
        [
            "/**",
            f" * @file {HEADER_NAME}",
            " * @brief frac_paper_params: the paper's law (comfort.toml) for the C unit tests.",
            " */",
            "#ifndef FRAC_PAPER_PARAMS_H",
            "#define FRAC_PAPER_PARAMS_H",
            "",
            '#include "frac_law.h"',
            "",
            "/** Parameters of comfort.toml; their FAM tables are frac_paper_params.fam_lambda / fam_kd. */",
            "extern const frac_params frac_paper_params;",
            "",
            "#endif /* FRAC_PAPER_PARAMS_H */",
            "",
        ]
    )


def render_source(cal: Calibration) -> str:
    lines = [
        "/**",
        f" * @file {SOURCE_NAME}",
        " * @brief frac_paper_params and its Table 1 schedule (comfort.toml).",
        " */",
        '#include "frac_paper_params.h"',
        "",
        *table_arrays(cal, "paper_fam_lambda", "paper_fam_kd", storage="static "),
        *params_initializer(cal, "frac_paper_params", "paper_fam_lambda", "paper_fam_kd"),
        "",
    ]
    return first_line(cal, GENERATOR) + "\n".join(lines)


def outputs(cal: Calibration | None = None, out_dir: Path = OUT_DIR) -> dict[Path, str]:
    """Generated files (path -> text) for ``cal`` (default: the packaged comfort.toml)."""
    cal = cal if cal is not None else load_calibration("comfort")
    return {out_dir / HEADER_NAME: render_header(cal), out_dir / SOURCE_NAME: render_source(cal)}
