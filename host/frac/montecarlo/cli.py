"""``frac montecarlo``: a robustness study of many cars on many roads, on Dask distributed.

Hooked into :mod:`frac.cli` by :func:`add_parser`; :func:`run` is the command. User errors are
:class:`frac.montecarlo.errors.MonteCarloError`: one line, exit status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from frac.montecarlo.errors import MonteCarloError

DESCRIPTION = """\
Run a Monte-Carlo robustness study: N cars per controller, each with its own sprung mass, inertias,
spring, damper and tyre rates, dry friction, speed and ISO 8608 road (class and seed), drawn from the
distributions of a study file (TOML; `frac montecarlo --print-example` shows one with every
parameter). Car i draws from its own random stream (seed, i), so the same study gives the same
table on one worker or on many.

The cars run in chunks (one compiled batch per Dask task) on Dask distributed: by default a local
cluster with one worker process per core; --scheduler tcp://HOST:PORT runs on an existing cluster
(its workers need frac installed). Progress is reported per finished task.

Output folder: montecarlo.parquet (one row per controller and car: the sampled parameters and every
ride metric of docs/metrics.md), montecarlo_violin.png and montecarlo_cdf.png (distribution of the
key metrics per controller) and run.json (docs/results.md). The files are written when the study is
complete; one folder holds one run (--overwrite replaces it). Method and measured speed:
docs/montecarlo.md.
"""

EPILOG = """\
examples:
  frac montecarlo --print-example > study.toml     a study file to edit
  frac montecarlo study.toml --out results/mc
  frac montecarlo study.toml --cars 10000 --scheduler tcp://10.0.0.5:8786
  frac montecarlo --cars 64 --duration 5 --workers 2    the built-in example, smaller
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``montecarlo`` to the ``frac`` sub-commands."""
    p = subparsers.add_parser(
        "montecarlo",
        help="Monte-Carlo robustness study over car and road distributions, on Dask (Parquet + plots)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("study", nargs="?", type=Path, default=None, metavar="STUDY.toml",
                   help="study file; without one, the built-in example (see --print-example)")  # fmt: skip
    p.add_argument("--print-example", action="store_true", help="print an example study file and exit")
    g = p.add_argument_group("overrides of the study file")
    g.add_argument("--cars", type=int, metavar="N", help="cars per controller")
    g.add_argument("--duration", type=float, metavar="S", help="simulated seconds per car")
    g.add_argument("--controller", metavar="LIST", help="comma-separated controllers")
    g.add_argument("--chunk", type=int, metavar="N", help="cars per Dask task")
    g.add_argument("--seed", type=int, metavar="N", help="master seed")
    g.add_argument("--calibration", type=Path, default=None, metavar="FILE",
                   help="calibration TOML (default: the packaged default.toml)")  # fmt: skip
    g = p.add_argument_group("Dask")
    g.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask scheduler instead")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("results/montecarlo"), metavar="DIR",
                   help="output folder (default: %(default)s)")  # fmt: skip
    g.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    g.add_argument("--quiet", action="store_true", help="no progress lines")
    from frac.cli import add_results_options

    add_results_options(p)
    p.set_defaults(func=run)
    return p


def _overridden(spec: Any, args: argparse.Namespace) -> Any:
    from frac.montecarlo.spec import parse_spec

    doc: dict[str, Any] = {
        "cars": spec.cars, "duration_s": spec.duration_s, "seed": spec.seed, "chunk_cars": spec.chunk_cars,
        "controllers": list(spec.controllers), "distributions": spec.distributions,
    }  # fmt: skip
    for key, value in (("cars", args.cars), ("duration_s", args.duration), ("chunk_cars", args.chunk),
                       ("seed", args.seed)):  # fmt: skip
        if value is not None:
            doc[key] = value
    if args.controller is not None:
        doc["controllers"] = [c.strip() for c in args.controller.split(",") if c.strip()]
    return dataclasses.replace(parse_spec(doc, spec.source), source=spec.source)


def _summary(table: Any, controllers: tuple[str, ...]) -> str:
    from frac.montecarlo.plot import KEY_METRICS

    lines = [f"{'metric':28s} {'controller':18s} {'median':>10s} {'p95':>10s} {'max':>10s}"]
    for metric in KEY_METRICS:
        for c in controllers:
            x = table.loc[table["controller"] == c, metric]
            lines.append(f"{metric:28s} {c:18s} {x.median():10.4g} {x.quantile(0.95):10.4g} {x.max():10.4g}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """The ``frac montecarlo`` command."""
    from frac.montecarlo.engine import check_scheduler, chunks, run_study
    from frac.montecarlo.spec import EXAMPLE, load_spec

    if args.print_example:
        sys.stdout.write(EXAMPLE)
        return 0
    spec = _overridden(load_spec(args.study), args)
    calibration = None if args.calibration is None else str(args.calibration)
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    if args.workers is not None and args.workers < 1:
        raise MonteCarloError(f"--workers must be >= 1, got {args.workers}")
    n_tasks = len(chunks(spec))
    started = time.perf_counter()
    if not args.quiet:
        print(f"{spec.cars} cars x {len(spec.controllers)} controllers x {spec.duration_s:g} s, {n_tasks} tasks of "
              f"<= {spec.chunk_cars} cars ({spec.source})", file=sys.stderr)  # fmt: skip

    def progress(done: int, total: int, rows: int) -> None:
        if not args.quiet:
            wall = time.perf_counter() - started
            end = "\n" if done == total else "\r"
            sys.stderr.write(f"  tasks {done}/{total}  car-runs {rows}  {wall:6.1f} s  "
                             f"{rows * spec.duration_s / max(wall, 1e-9):8.0f} car-s/s{end}")  # fmt: skip
            sys.stderr.flush()

    from frac.calibration import load_calibration
    from frac.cli import limits_of, results_dir
    from frac.montecarlo.run import METRIC_SIGNALS
    from frac.resources import plan
    from frac.results_dir import atomic_output
    from frac.simulate import estimate_simulation

    cal = load_calibration(args.calibration)
    limits = limits_of(args)  # per task: one chunk of cars in one worker
    plan(estimate_simulation(cal, spec.duration_s, spec.chunk_cars, spec.chunk_cars, METRIC_SIGNALS, False), limits)
    with results_dir(args, "montecarlo", [cal.source]) as rd:
        out_dir: Path = rd.path
        table = run_study(spec, calibration, scheduler=args.scheduler, workers=args.workers, progress=progress,
                          limits=limits)  # fmt: skip
        wall = time.perf_counter() - started
        target = out_dir / "montecarlo.parquet"
        with atomic_output(target) as tmp:
            table.to_parquet(tmp, engine="pyarrow", index=False)
        written = [target]
        if not args.no_plots:
            from frac.montecarlo.plot import plot_distributions

            written += plot_distributions(table, out_dir, spec.controllers)
    print(_summary(table, spec.controllers))
    print(f"\n{len(table)} car-runs in {wall:.1f} s ({len(table) * spec.duration_s / wall:.0f} car-seconds per second)")
    for path in written:
        print(f"wrote {path}")
    return 0
