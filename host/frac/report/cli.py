"""``frac report``: the validation report — every figure of the paper, every claim checked, one HTML page.

Hooked into :mod:`frac.cli` by :func:`add_parser`; :func:`run` is the command. Bad options raise
:class:`ReportError` (one line, exit status 2, via ``frac``'s error handler).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

DESCRIPTION = """\
Build the validation report of FRAC against the paper: one self-contained page DIR/index.html (every image
inline, no network needed to read it) plus every figure as PNG and SVG, report.json (the claims, the tables and
the timings, machine-readable) and run.json (what ran, whether it completed, every file with its SHA-256). One
folder holds one run: a non-empty DIR is refused unless --overwrite (docs/results.md).

Sections, each with the command that reproduces it: 1 scenario and calibration (hash, version, the paper's
Appendix B/C values beside the ones used); 2 figures 6-10 on the limited ramp (passive, FLC, PID, FRAC float and
fixed-point, the road input drawn); 3 figures 11-14, frequency responses in dB with phase on an adaptive grid;
4 figure 15, sprung-mass variation; 5 ISO 8608 C at 20 m/s and D at 10 m/s: Wk-weighted acceleration spectra,
RMS/VDV table, travel and tyre-load distributions; 6 the trade-off map on the full-car LQR frontier with each
controller's distance to it; 7 the claims table: each claim of the paper, as written, decided from the data
(holds / partly / does not hold, thresholds in docs/report.md); 8 implementation evidence: fixed vs float,
SIL vs HIL in lockstep (must be 0), FAM table error, Cortex-M figures of the last benchmarks/bench_target.py run.

Several --calibration files are compared side by side (FRAC of each; passive, FLC and PID from the first; all
must describe the same vehicle). The LQR frontier runs in a worker process beside the simulations."""

EPILOG = """\
examples:
  frac report --overwrite                             the report of record (about 2-3 min on two cores)
  frac report --quick --out results/report-quick      shorter runs and coarser grids (about 1 min), for CI
  frac report --calibration default.toml --calibration comfort.toml --out results/cmp
"""


#: most frontier worker processes (each a spawned interpreter of about 150 MB)
MAX_WORKERS = 32


class ReportError(ValueError):
    """A report that cannot be made as asked; one-line message."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``report`` to the ``frac`` sub-commands."""
    p = subparsers.add_parser(
        "report",
        help="the validation report: the paper's figures 6-15, random roads, the LQR frontier, the claims checked, "
        "implementation evidence, as one HTML page",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--calibration",
        metavar="FILE",
        type=Path,
        action="append",
        default=None,
        help="calibration TOML, repeatable: FRAC is shown for each (default: the packaged default.toml)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("results/report"),
        metavar="DIR",
        help="output folder, empty or new (default: %(default)s)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run in a non-empty output folder: deletes only the files its run.json lists "
        "(without it a non-empty folder is refused: one folder holds one run)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="shorter records, coarser frequency grid, fewer frontier points (CI; not the report of record)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="processes for the LQR frontier beside the simulations; 0 computes it inline (default: %(default)s)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """The ``frac report`` command."""
    from dataclasses import replace

    from frac.report.config import FULL, QUICK

    if not 0 <= args.workers <= MAX_WORKERS:
        raise ReportError(f"--workers must be 0..{MAX_WORKERS}, got {args.workers}")
    argv = ["frac", *getattr(args, "argv", ["report"])]
    cfg = replace(QUICK if args.quick else FULL, workers=args.workers)
    started = time.perf_counter()
    out = make_report(args.calibration or [None], args.out, cfg, quiet=args.quiet, command=shlex.join(argv),
                      overwrite=args.overwrite, namespace=args)  # fmt: skip
    print(f"wrote {args.out / 'index.html'} ({len(out.files)} files) in {time.perf_counter() - started:.0f} s")
    return 0


def make_report(calibrations: Sequence[Path | None], out_dir: Path, cfg: Any, *, quiet: bool = True,
                command: str = "frac report", overwrite: bool = False,
                namespace: argparse.Namespace | None = None) -> Any:  # fmt: skip
    """Build the report of ``calibrations`` (None: the packaged default) with configuration ``cfg`` into ``out_dir``.

    ``out_dir`` is claimed as a :class:`frac.results_dir.ResultsDir` (refused when not empty, unless
    ``overwrite``); ``namespace`` (the command's arguments) learns it as ``results`` for the
    interrupt message. Returns the :class:`frac.report.output.OutputFolder` written. The Python
    entry point of ``frac report``.
    """
    from frac import __version__
    from frac.calibration import load_calibration
    from frac.report.build import build_report
    from frac.report.config import calibration_names
    from frac.report.output import OutputFolder
    from frac.report.paper import calibration_id
    from frac.results_dir import ResultsDir
    from frac.simulate import stderr_progress

    started = time.perf_counter()
    cals = [load_calibration(p) for p in calibrations]
    for c in cals[1:]:
        if c.vehicle != cals[0].vehicle:
            raise ReportError(f"{c.source} describes another vehicle than {cals[0].source}: one report is for one car")
    names = calibration_names(cals)

    def say(text: str) -> None:
        if not quiet:
            print(f"[{time.perf_counter() - started:6.1f} s] {text}", file=sys.stderr, flush=True)

    def progress(label: str) -> Any:
        return None if quiet else stderr_progress(label)

    ids = [calibration_id(c, n) for c, n in zip(cals, names, strict=True)]
    settings = {"generator": "frac report", "frac_version": __version__, "configuration": cfg.name,
                "calibration_names": [i.name for i in ids]}  # fmt: skip
    rd = ResultsDir(out_dir, "report", overwrite=overwrite, calibrations=[i.path for i in ids],
                    argv=shlex.split(command), settings=settings)  # fmt: skip
    if namespace is not None:
        namespace.results = rd
    with rd:
        out = OutputFolder(rd)
        say(f"report '{cfg.name}' of {', '.join(names)} into {out_dir}")
        build_report(cals, names, cfg, out, say, progress, started, command)
    return out
