"""``frac frontier``: the full-car LQR frontier on ISO 8608 roads, and where measured controllers sit on it.

Hooked into :mod:`frac.cli` by :func:`add_parser`; :func:`run` is the command. User errors are
raised as :class:`frac.frontier.errors.FrontierError`, which ``frac`` reports in one line with exit
status 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from frac import __version__
from frac.frontier.errors import FrontierError as CliError

DEFAULT_CONTROLLERS = "passive,flc,pid,frac"
HEAVE_COSTS = ("unweighted", "wk")
MAX_SEEDS = 1000
MAX_GRID_POINTS = 20_000
MAX_DESIGNS = 400
#: one constrained LQR design (an SLSQP search of some hundred Riccati solutions), s: a fixed part and one per
#: frequency point (measured on the 2-core development machine: 80 s for the default 17 designs of 401 points)
SECONDS_PER_DESIGN = 2.5
SECONDS_PER_DESIGN_GRID_POINT = 0.006

DESCRIPTION = """\
Compute the optimal reference for road holding versus comfort: the centralised full-state LQR of the
linearised full car (no preview), driven by the ISO 8608 road spectrum the simulations use (coherent
left/right tracks, rear wheels delayed by (a+b)/v), evaluated exactly in the frequency domain.

For each road it writes the Pareto set - the least RMS heave acceleration at the centre of gravity
(unweighted, and ISO 2631 Wk-weighted) that an LQR design reaches with RMS suspension travel and RMS
dynamic tyre load on every corner within a budget, and pitch and roll acceleration no worse than
passive - on a grid of budgets scaled from passive's own. It then runs each controller in the time
domain (frac simulate, one car per seed, seeds pooled) and reports its "distance to the frontier":
the frontier's comfort gain at the controller's own travel, tyre-load, pitch and roll budget minus the
controller's own gain, both against passive, in percentage points (pp).

Output folder: frontier.json (rewritten after every stage, "complete": true at the end) and one plot
per road and heave weighting, frontier_<class><speed>_<unweighted|wk>.png, and run.json (docs/results.md):
one folder holds one run, a non-empty one is refused unless --overwrite. The method, the checks and the
measured figures are in docs/frontier.md.
"""

EPILOG = """\
examples:
  frac frontier                                   ISO C @ 20 m/s and ISO D @ 10 m/s; passive, flc, pid, frac
  frac frontier --road-class C --speed 20 --no-measure
  frac frontier --controller passive,frac --calibration default.toml comfort.toml --out results/cmp

The defaults take a few minutes on two cores (progress lines on stderr).
"""


def _floats(text: str, option: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise CliError(f"{option} takes comma-separated numbers, got {text!r}") from None
    if not values:
        raise CliError(f"{option} needs at least one number")
    if any(not 0.0 < v < float("inf") for v in values):
        raise CliError(f"{option} values must be finite and > 0, got {text!r}")
    return values


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``frontier`` to the ``frac`` sub-commands."""
    from frac.frontier.budget import DEFAULT_CONTROL_WEIGHT
    from frac.frontier.measure import DEFAULT_DURATION_S
    from frac.frontier.pareto import DEFAULT_TRAVEL_SCALES, DEFAULT_TYRE_SCALES
    from frac.frontier.spectra import DEFAULT_GRID_POINTS

    p = subparsers.add_parser(
        "frontier",
        help="full-car LQR frontier (comfort vs travel and tyre load) and each controller's distance to it",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    g = p.add_argument_group("road")
    g.add_argument("--road", default="iso8608", choices=("iso8608",),
                   help="road model; only iso8608 has a spectrum (default: %(default)s)")  # fmt: skip
    g.add_argument("--road-class", metavar="CLASS[,CLASS]",
                   help="ISO 8608 class(es) A..H, paired with --speed (C,D with 20,10). Default: C at 20 m/s "
                        "and D at 10 m/s")  # fmt: skip
    g.add_argument("--speed", metavar="M/S[,M/S]",
                   help="vehicle speed(s), m/s: one per class, or one for all (default with --road-class: 20)")
    g = p.add_argument_group("controllers, measured in the time domain")
    g.add_argument("--controller", default=DEFAULT_CONTROLLERS, metavar="LIST",
                   help="comma-separated controllers to place on the frontier (default: %(default)s); passive is "
                        "always measured, as the reference")  # fmt: skip
    g.add_argument("--calibration", metavar="FILE", type=Path, nargs="+", default=None,
                   help="calibration TOML(s): the first one's vehicle is the frontier's; every controller except "
                        "passive is measured with each file (all must describe the same vehicle). Default: the "
                        "packaged default.toml")  # fmt: skip
    g.add_argument("--seeds", type=int, default=3, metavar="N",
                   help="road seeds 0..N-1, one car each, pooled (default: %(default)s)")
    g.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help="simulated time per seed, s (default: %(default)g)")
    g.add_argument("--no-measure", action="store_true", help="the frontier only: no time-domain runs")
    g = p.add_argument_group("frontier")
    g.add_argument("--travel-scales", default=",".join(f"{v:g}" for v in DEFAULT_TRAVEL_SCALES), metavar="LIST",
                   help="Pareto grid: RMS travel budgets as multiples of passive's (default: %(default)s)")
    g.add_argument("--tyre-scales", default=",".join(f"{v:g}" for v in DEFAULT_TYRE_SCALES), metavar="LIST",
                   help="Pareto grid: RMS dynamic tyre-load budgets as multiples of passive's (default: %(default)s)")
    g.add_argument("--control-weight", type=float, default=DEFAULT_CONTROL_WEIGHT, metavar="R",
                   help="LQR weight on (force / (sprung mass x passive RMS heave acc.))^2 per corner; at 1e-3 the "
                        "frontier is within 1 pp of its cheap-control limit (default: %(default)g)")  # fmt: skip
    g.add_argument("--grid-points", type=int, default=DEFAULT_GRID_POINTS, metavar="N",
                   help="frequency points across the ISO band, log-spaced; more are used where the wheelbase "
                        "delay needs them (default: %(default)s)")  # fmt: skip
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("results/frontier"), metavar="DIR",
                   help="output folder (default: %(default)s)")
    g.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    g.add_argument("--quiet", action="store_true", help="no progress lines")
    from frac.cli import add_results_options

    add_results_options(p)
    p.set_defaults(func=run)
    return p


def _cases(args: argparse.Namespace) -> list[Any]:
    from frac.calibration.limits import limit
    from frac.frontier.measure import STANDARD_CASES, RoadCase
    from frac.road import ISO8608_CLASS_GD_N0_M3

    if args.road_class is None and args.speed is None:
        return list(STANDARD_CASES)
    classes = [c.strip().upper() for c in (args.road_class or "C").split(",") if c.strip()]
    for c in classes:
        if c not in ISO8608_CLASS_GD_N0_M3:
            raise CliError(f"--road-class {c!r} is not an ISO 8608 class (A..H)")
    speeds = _floats(args.speed, "--speed") if args.speed is not None else [20.0]
    for v in speeds:
        problem = limit("vehicle.speed_m_per_s").violation("--speed", v)  # the calibration's own range
        if problem is not None:
            raise CliError(problem)
    if len(classes) == 1 and len(speeds) > 1:
        classes *= len(speeds)
    if len(speeds) == 1 and len(classes) > 1:
        speeds *= len(classes)
    if len(classes) != len(speeds):
        raise CliError(f"--road-class has {len(classes)} values and --speed {len(speeds)}: give one or as many")
    return [RoadCase(c, s) for c, s in zip(classes, speeds, strict=True)]


def _calibrations(args: argparse.Namespace) -> list[Any]:
    from frac.calibration import load_calibration

    paths: Sequence[Path | None] = args.calibration or [None]
    cals = [load_calibration(p) for p in paths]
    for c in cals[1:]:
        if c.vehicle != cals[0].vehicle:
            raise CliError(f"{c.source} describes another vehicle than {cals[0].source}: one frontier is for one car")
    return cals


def _check(args: argparse.Namespace) -> tuple[list[str], list[float], list[float]]:
    from frac.controllers import CONTROLLER_NAMES

    controllers = [n.strip() for n in args.controller.split(",") if n.strip()]
    for n in controllers:
        if n not in CONTROLLER_NAMES:
            raise CliError(f"unknown controller {n!r}; choose from {', '.join(CONTROLLER_NAMES)}")
    if not 1 <= args.seeds <= MAX_SEEDS or not 0.0 < args.duration < float("inf"):
        raise CliError(f"--seeds must be >= 1 (at most {MAX_SEEDS}) and --duration > 0 s")
    if not 0.0 < args.control_weight < float("inf") or not 3 <= args.grid_points <= MAX_GRID_POINTS:
        raise CliError(f"--control-weight must be > 0 and --grid-points 3..{MAX_GRID_POINTS}")
    scales = _floats(args.travel_scales, "--travel-scales"), _floats(args.tyre_scales, "--tyre-scales")
    if len(scales[0]) * len(scales[1]) > MAX_DESIGNS:
        raise CliError(f"--travel-scales x --tyre-scales gives {len(scales[0]) * len(scales[1])} LQR designs per "
                       f"road: at most {MAX_DESIGNS}")  # fmt: skip
    return controllers, scales[0], scales[1]


def _estimate(args: argparse.Namespace, n_cases: int, n_runs: int, cal: Any, n_designs: int) -> Any:
    """The frontier's time (LQR designs over the grid) and its measured runs' memory and time, summed."""
    from frac.resources import Estimate
    from frac.simulate import ALL_SIGNALS, estimate_simulation

    lqr_s = n_cases * (n_designs + 2) * (SECONDS_PER_DESIGN + args.grid_points * SECONDS_PER_DESIGN_GRID_POINT)
    if args.no_measure:
        return Estimate("the frontier", 0, 0, 0.0, 0.0, 0.0, lqr_s)
    one = estimate_simulation(cal, args.duration, args.seeds, args.seeds, ALL_SIGNALS, False)
    runs = n_cases * (1 + n_runs)
    return Estimate(f"the frontier and {runs} measured runs of {args.seeds} car(s) x {args.duration:g} s",
                    one.n_steps, one.n_cars, one.recorded_bytes, one.road_bytes, one.other_bytes,
                    lqr_s + runs * one.seconds)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """The ``frac frontier`` command: every check, the estimate, then the run in its claimed folder."""
    from frac.cli import limits_of, results_dir
    from frac.resources import plan

    controllers, travel_scales, tyre_scales = _check(args)
    cases = _cases(args)
    cals = _calibrations(args)
    seeds = tuple(range(args.seeds))
    limits = limits_of(args)
    n_runs = sum(1 for name in controllers if name != "passive") * len(cals)
    plan(_estimate(args, len(cases), n_runs, cals[0], len(travel_scales) * len(tyre_scales)), limits)
    with results_dir(args, "frontier", [c.source for c in cals]) as rd:
        return _run(args, rd.path, controllers, travel_scales, tyre_scales, cases, cals, seeds, limits)


def _run(
    args: argparse.Namespace,
    out_dir: Path,
    controllers: list[str],
    travel_scales: list[float],
    tyre_scales: list[float],
    cases: list[Any],
    cals: list[Any],
    seeds: tuple[int, ...],
    limits: Any,
) -> int:
    from frac.frontier.budget import Frontier, distance_to_frontier
    from frac.frontier.measure import measure, measure_passive
    from frac.frontier.pareto import pareto_set, road_document, write_json
    from frac.frontier.plot import plot_frontier
    from frac.frontier.spectra import RoadSpectrum
    from frac.simulate import stderr_progress

    started = time.perf_counter()

    def say(text: str) -> None:
        if not args.quiet:
            print(f"[{time.perf_counter() - started:6.1f} s] {text}", file=sys.stderr, flush=True)

    def progress(label: str) -> Any:
        return None if args.quiet else stderr_progress(label)

    runs = [(name if len(cals) == 1 else f"{name} ({Path(cal.source).stem})", name, cal)
            for name in controllers if name != "passive" for cal in cals]  # fmt: skip
    doc: dict[str, Any] = {
        "generator": "frac frontier",
        "frac_version": __version__,
        "complete": False,
        "settings": {
            "calibrations": [c.source for c in cals], "controllers": controllers, "seeds": list(seeds),
            "duration_s": args.duration, "travel_scales": travel_scales, "tyre_scales": tyre_scales,
            "control_weight": args.control_weight, "grid_points": args.grid_points, "measured": not args.no_measure,
        },
        "roads": {},
    }  # fmt: skip
    json_path = out_dir / "frontier.json"
    summary: list[str] = []
    for case in cases:
        spectrum = RoadSpectrum.for_vehicle(cals[0].vehicle, case.road_class, case.speed_m_per_s)
        frontier = Frontier(cals[0], spectrum, control_weight=args.control_weight, grid_points=args.grid_points)
        say(f"{case.label}: passive (frequency domain): RMS heave acc. {frontier.passive.heave_acc_rms_m_s2:.3f} "
            f"m/s², Wk {frontier.passive.heave_acc_wk_rms_m_s2:.3f} m/s²")  # fmt: skip
        at_passive = {h: frontier.best_at(frontier.passive_budget, h) for h in HEAVE_COSTS}
        free_attitude = frontier.passive_budget.scaled(1.0, 1.0, None)  # pitch and roll unconstrained
        heave_only = {h: frontier.best_at(free_attitude, h) for h in HEAVE_COSTS}
        say(f"{case.label}: frontier at passive's budget: heave {frontier.gain_pp(at_passive['unweighted']):+.1f} "
            f"%, Wk {frontier.gain_pp(at_passive['wk']):+.1f} % (with pitch and roll free: "
            f"{frontier.gain_pp(heave_only['unweighted']):+.1f} %, {frontier.gain_pp(heave_only['wk']):+.1f} %)")
        pareto = pareto_set(frontier, travel_scales, tyre_scales, step=say)
        measurements: dict[str, Any] = {}
        distances: dict[str, Any] = {}
        passive = None

        def write(key: str = case.key, frontier: Any = frontier, pareto: Any = pareto,
                  at_passive: Any = at_passive, heave_only: Any = heave_only) -> None:  # fmt: skip
            doc["roads"][key] = road_document(
                frontier, pareto=pareto, at_passive=at_passive, heave_only_at_passive=heave_only,
                measurements=measurements, distances=distances, passive_measured=passive,  # noqa: B023
            )  # fmt: skip
            write_json(doc, json_path)

        write()
        if not args.no_measure:
            passive = measure_passive(cals[0], case, seeds=seeds, duration_s=args.duration,
                                      progress=progress(f"passive {case.key}"), limits=limits)  # fmt: skip
            measurements["passive"] = passive
            for label, name, cal in runs:
                m = measure(cal, name, case, seeds=seeds, duration_s=args.duration, label=label,
                            progress=progress(f"{label} {case.key}"), limits=limits)  # fmt: skip
                measurements[label] = m
                d = distances[label] = distance_to_frontier(frontier, m, passive)
                say(f"{case.label}: {label}: heave {d.controller_gain_pp['unweighted']:+.1f} % (frontier "
                    f"{d.frontier_gain_pp['unweighted']:+.1f} %), Wk {d.controller_gain_pp['wk']:+.1f} % "
                    f"(frontier {d.frontier_gain_pp['wk']:+.1f} %)")  # fmt: skip
                write()
        if not args.no_plots:
            for h in HEAVE_COSTS:
                plot_frontier(frontier, pareto, h, out_dir / f"frontier_{case.key}_{h}.png",
                              measurements={k: v for k, v in measurements.items() if k != "passive"},
                              passive_measured=passive, distances=distances)  # fmt: skip
        summary += _summary(case.label, frontier, at_passive, distances)
        write()
    doc["complete"] = True
    write_json(doc, json_path)
    print("\n".join(summary))
    print(f"\nwrote {json_path}{'' if args.no_plots else ' and plots'} to {out_dir}")
    return 0


def _summary(label: str, frontier: Any, at_passive: Any, distances: Any) -> list[str]:
    lines = [f"{label}: the frontier at passive's own budget is {frontier.gain_pp(at_passive['unweighted']):.1f} % "
             f"below passive in RMS heave acceleration, {frontier.gain_pp(at_passive['wk']):.1f} % Wk-weighted"]
    if distances:
        lines.append(f"  {'controller':24s} {'heave gain':>10s} {'frontier':>9s} {'distance':>9s}   "
                     f"{'Wk gain':>8s} {'frontier':>9s} {'distance':>9s}")  # fmt: skip
        for name, d in distances.items():
            cg, fg, dist = d.controller_gain_pp, d.frontier_gain_pp, d.distance_pp
            lines.append(f"  {name:24s} {cg['unweighted']:+9.1f}% {fg['unweighted']:+8.1f}% "
                         f"{dist['unweighted']:+7.1f}pp   {cg['wk']:+7.1f}% {fg['wk']:+8.1f}% {dist['wk']:+7.1f}pp")
    return lines
