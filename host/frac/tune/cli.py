"""``frac tune``: search the law's calibration for the most comfort within road-holding limits.

Hooked into :mod:`frac.cli` by :func:`add_parser`; :func:`run` is the command. User errors are
:class:`frac.tune.errors.TuneError` (one line, exit 2).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

from frac import __version__
from frac.tune.errors import TuneError

DESCRIPTION = """\
Search the FRAC law's calibration for the most ride comfort within road-holding limits, on a batch of cars
(the calibration's vehicle, unladen and with each --payload-kg, the controller not told) over ISO 8608 roads
(coherent left/right tracks, rear delayed).

Searched (docs/tuning.md): tau0 (reference time constant, s), lambda and kd (the schedule's gains at its
centre, set through frac.schedule.SF2_lambda / SF2_KD), k0_share, c0_share, c0_hi (nominal stiffness, body-
band damping and damping above the split as shares of the vehicle's spring and damper) and split_hz (the
damping split f_c). Each candidate is evaluated exactly on the linearised closed loop (the fuzzy schedule
frozen at its centre, robust and adaptive terms left out; the sampled law's timing kept: it reproduces frac
simulate on the same road to 0.02 %): RMS heave acceleration (unweighted and ISO 2631 Wk), travel and dynamic
tyre load per corner on each road, the heave sine dwell (1 Hz bounce gain, wheel-hop tyre-load peak) and the
limited ramp, all as ratios to passive. Comfort = mean over cars and roads of (heave + Wk heave) / 2,
minimised by scipy.optimize.differential_evolution (seeded: the same command gives the same calibration) with
the constraints handled by DE (feasible first). The winner is then simulated with the real law (fuzzy
schedule, robust and adaptive terms, force limit) in the time domain and set beside the linear prediction.

Writes to --out: tuned.toml (the base calibration with only the tuned [frac] keys changed, comments kept),
tune.json (settings, bounds, constraints, the winner's linear and time-domain figures, every candidate's
summary), tune_pareto.png (comfort vs worst-corner tyre load and travel: candidates, passive, the LQR
frontier at the same budgets, the winner) and run.json (what ran, complete or not). Ctrl-C stops the search
and writes the best candidate so far (run.json "complete": false).
"""

EPILOG = """\
examples:
  frac tune                                            defaults: ISO C@20 + D@10, payloads 0,300 kg
  frac tune --fix split_hz=0 --fix k0_share=1 --free tau0,lambda,kd,c0_hi
  frac tune --max-tyre-load 1.05 --max-travel off --payload-kg 0 --maxiter 10
  frac tune --fix tau0=0.3 --fix lambda=7.5 --fix kd=1200 --fix k0_share=1 --fix c0_share=1 --fix c0_hi=1 \\
            --fix split_hz=0                           evaluates comfort.toml's law (the paper's)

The search with no options took 16 min on two busy cores, 5 min of CPU (docs/tuning.md §7).
"""

_CONSTRAINT_OPTIONS = (
    ("tyre_load_rms", "--max-tyre-load", 1.0, "RMS dynamic tyre load, every corner, car and road"),
    ("travel_rms", "--max-travel", 1.05, "RMS suspension travel, every corner, car and road"),
    ("tyre_peak", "--max-tyre-peak", 1.0, "heave-dwell dynamic tyre-load peak over 5-14 Hz, every corner and car"),
    ("bounce_gain", "--max-bounce-gain", 0.4, "heave-dwell bounce gain at 1 Hz, every car"),
    ("ramp_acc", "--max-ramp-acc", 0.5, "limited ramp RMS heave acceleration, every car"),
)


#: most cars of the batch, largest --grid-points and --verify-seeds
MAX_CARS = 8
MAX_PAYLOAD_KG = 5000.0
MAX_GRID_POINTS = 20_000
MAX_VERIFY_SEEDS = 100


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``tune`` to the ``frac`` sub-commands."""
    from frac.tune.params import PARAMETERS
    from frac.tune.search import DEFAULT_MAXITER, DEFAULT_POLISH_ITERATIONS, DEFAULT_POPSIZE, DEFAULT_SEED, DEFAULT_TOL
    from frac.tune.verify import DEFAULT_VERIFY_DURATION_S

    table = "; ".join(f"{p.name} [{p.unit}] {p.lower:g}..{p.upper:g}" for p in PARAMETERS.values())
    p = subparsers.add_parser(
        "tune", help="search the law's calibration: most comfort within tyre-load and travel limits",
        description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    g = p.add_argument_group("what is tuned")
    g.add_argument("--calibration", default=None, metavar="FILE",
                   help="base calibration (a file, or a packaged name such as comfort); its vehicle is the car and "
                        "its values are those of the parameters not searched. Default: the packaged calibration")
    g.add_argument("--free", default=None, metavar="LIST",
                   help=f"parameters to search, comma-separated (default: all not --fix'ed). Parameters and their "
                        f"bounds: {table}")  # fmt: skip
    g.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a parameter at VALUE (or NAME=base: the base calibration's value); repeatable. "
                        "split_hz=0: no damping split (c0_share is then dropped, C0 = C0_hi)")  # fmt: skip
    g.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="search bounds of a free parameter, in its unit; repeatable")
    g = p.add_argument_group("cars and roads")
    g.add_argument("--payload-kg", default="0,300", metavar="LIST",
                   help="the batch: sprung payloads at the centre of gravity, kg (default: %(default)s)")
    g.add_argument("--road-class", metavar="CLASS[,CLASS]",
                   help="ISO 8608 class(es), paired with --speed. Default: C at 20 m/s and D at 10 m/s")
    g.add_argument("--speed", metavar="M/S[,M/S]", help="speed(s), m/s, one per class (default with --road-class: 20)")
    g.add_argument("--grid-points", type=int, default=401, metavar="N",
                   help="frequency points across each road's band (log-spaced; default: %(default)s)")
    g = p.add_argument_group("constraints (ratios to passive; 'off' drops one; closed-loop stability always)")
    for _, option, default, text in _CONSTRAINT_OPTIONS:
        g.add_argument(option, default=str(default), metavar="RATIO", help=f"{text} (default: %(default)s)")
    g = p.add_argument_group("search (scipy.optimize.differential_evolution)")
    g.add_argument("--seed", type=int, default=DEFAULT_SEED, help="random seed (default: %(default)s)")
    g.add_argument("--maxiter", type=int, default=DEFAULT_MAXITER, help="generations at most (default: %(default)s)")
    g.add_argument("--popsize", type=int, default=DEFAULT_POPSIZE,
                   help="population = popsize x free parameters (default: %(default)s)")
    g.add_argument("--tol", type=float, default=DEFAULT_TOL,
                   help="DE relative convergence tolerance (default: %(default)g)")
    g.add_argument("--polish-iterations", type=int, default=DEFAULT_POLISH_ITERATIONS, metavar="N",
                   help="SLSQP iterations polishing the DE winner (0: none; default: %(default)s)")
    g = p.add_argument_group("time-domain check of the winner (frac simulate, the real fuzzy law)")
    g.add_argument("--verify-duration", type=float, default=DEFAULT_VERIFY_DURATION_S, metavar="S",
                   help="simulated seconds per road and seed (default: %(default)g)")
    g.add_argument("--verify-seeds", type=int, default=1, metavar="N", help="road seeds 0..N-1 (default: %(default)s)")
    g.add_argument("--no-verify", action="store_true", help="skip the time-domain check")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("results/tune"), metavar="DIR",
                   help="output folder (default: %(default)s)")
    g.add_argument("--no-frontier", action="store_true", help="leave the LQR frontier out of the plot (saves ~1 min)")
    g.add_argument("--no-plot", action="store_true", help="skip the PNG")
    g.add_argument("--quiet", action="store_true", help="no progress on stderr")
    from frac.cli import add_results_options

    add_results_options(p)
    p.set_defaults(func=run)
    return p


def _ratio_or_off(text: str, option: str) -> float | None:
    if text.strip().lower() == "off":
        return None
    try:
        value = float(text)
    except ValueError:
        raise TuneError(f"{option} takes a ratio to passive or 'off', got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise TuneError(f"{option} must be a ratio > 0, got {text!r}")
    return value


def _payloads(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise TuneError(f"--payload-kg takes comma-separated kilograms, got {text!r}") from None
    if not values or any(not (math.isfinite(v) and v >= 0.0) for v in values) or len(set(values)) != len(values):
        raise TuneError(f"--payload-kg takes distinct finite payloads >= 0 kg, got {text!r}")
    if max(values) > MAX_PAYLOAD_KG:
        raise TuneError(f"--payload-kg: at most {MAX_PAYLOAD_KG:g} kg, got {max(values):g}")
    if len(values) > MAX_CARS:
        raise TuneError(f"--payload-kg: at most {MAX_CARS} cars in the batch, got {len(values)}")
    return values


def _settings(args: argparse.Namespace) -> tuple[Any, ...]:
    """Everything the run needs, checked before anything is written."""
    from frac.calibration import load_calibration
    from frac.frontier.cli import road_cases
    from frac.tune.params import point_of_calibration, search_space
    from frac.tune.problem import Constraints
    from frac.tune.search import SearchSettings

    if args.maxiter < 1 or args.popsize < 2:
        raise TuneError("--maxiter must be >= 1 and --popsize >= 2")
    if not (math.isfinite(args.tol) and args.tol > 0.0):
        raise TuneError("--tol must be > 0")
    if not (math.isfinite(args.verify_duration) and args.verify_duration > 0.0) or not (
            1 <= args.verify_seeds <= MAX_VERIFY_SEEDS):
        raise TuneError(f"--verify-duration must be > 0 s and --verify-seeds 1..{MAX_VERIFY_SEEDS}")
    if not 3 <= args.grid_points <= MAX_GRID_POINTS:
        raise TuneError(f"--grid-points must be 3..{MAX_GRID_POINTS}")
    constraints = Constraints(**{name: _ratio_or_off(getattr(args, opt[2:].replace("-", "_")), opt)
                                 for name, opt, _, _ in _CONSTRAINT_OPTIONS})  # fmt: skip
    base_path = args.calibration
    base = load_calibration(base_path)
    base_text = Path(base.source).read_text(encoding="utf-8")
    payloads = _payloads(args.payload_kg)
    cases = road_cases(args)
    try:
        base_point = point_of_calibration(base)
    except TuneError:
        base_point = None
    if base_point is None:  # per-corner values that are not one share: every such parameter must be fixed
        from frac.tune.params import LawPoint, schedule_centre

        lam_c, kd_c = schedule_centre(base)
        g = base.frac
        base_point = LawPoint(g.reference_time_constant_s, g.schedule.SF2_lambda * lam_c, g.schedule.SF2_KD * kd_c,
                              math.nan, math.nan, math.nan, g.damping_split_hz)  # fmt: skip
    space = search_space(base_point, args.free, args.fix, args.bounds)
    missing = [n for n, v in space.fixed.items() if not math.isfinite(v)]
    if missing:
        raise TuneError(f"the base calibration's {missing[0]} is not one share of the vehicle's: --fix it or --free it")
    _check_reachable(base, base_text, space)
    if not 0 <= args.polish_iterations <= 10_000:
        raise TuneError("--polish-iterations must be 0..10000")
    search = SearchSettings(args.seed, args.maxiter, args.popsize, args.tol, args.polish_iterations)
    return base, base_text, base_point, payloads, cases, constraints, space, search


def _check_reachable(base: Any, base_text: str, space: Any) -> None:
    """Every calibration the search can write must load: the file at all lower and at all upper bounds (each key
    depends on one parameter, monotonically) is written and parsed against the calibration's rows."""
    from frac.tune.calfile import checked_calibration, rewrite, tuned_keys

    for end, x in (("lower", [lo for lo, _ in space.bounds]), ("upper", [hi for _, hi in space.bounds])):
        keys = tuned_keys(space.point(x), base)
        try:
            checked_calibration(rewrite(base_text, keys), keys, "tuned.toml")
        except TuneError as exc:
            what = str(exc).split(": ", 1)[-1]
            raise TuneError(f"the search space's {end} bounds (or a --fix value) give a calibration FRAC refuses: "
                            f"{what}") from None  # fmt: skip


#: seconds of one linear evaluation per car and per road, and per car for the dwell, ramp and poles (measured on
#: the 2-core development machine: 0.115 s CPU for 2 cars x 2 roads; docs/tuning.md §7)
SECONDS_PER_CAR_ROAD = 0.012
SECONDS_PER_CAR = 0.035


def _estimate(args: argparse.Namespace, base: Any, n_free: int, n_cars: int, n_cases: int) -> Any:
    """The run's time: the search's evaluations, the frontier's designs and the time-domain check's runs."""
    from frac.frontier.cli import SECONDS_PER_DESIGN, SECONDS_PER_DESIGN_GRID_POINT
    from frac.resources import Estimate
    from frac.simulate import ALL_SIGNALS, estimate_simulation
    from frac.tune.frontier_ref import budgets_around

    evaluations = (args.popsize * n_free * (args.maxiter + 1) + args.polish_iterations * (n_free + 8)) if n_free else 1
    search_s = evaluations * n_cars * (SECONDS_PER_CAR + n_cases * SECONDS_PER_CAR_ROAD)
    frontier_s = 0.0 if args.no_plot or args.no_frontier else (
        len(budgets_around(1.0, 1.0)) * n_cases * 2 * (SECONDS_PER_DESIGN + args.grid_points
                                                       * SECONDS_PER_DESIGN_GRID_POINT))  # fmt: skip
    what = f"the search ({evaluations} evaluations of {n_cars} car(s) x {n_cases} road(s))"
    if args.no_verify:
        return Estimate(what, 0, 0, 0.0, 0.0, 0.0, search_s + frontier_s)
    cars = n_cars * args.verify_seeds
    one = estimate_simulation(base, args.verify_duration, cars, cars, ALL_SIGNALS, False)
    return Estimate(f"{what} and {2 * n_cases} time-domain runs of {cars} car(s) x {args.verify_duration:g} s",
                    one.n_steps, one.n_cars, one.recorded_bytes, one.road_bytes, one.other_bytes,
                    search_s + frontier_s + 2 * n_cases * one.seconds)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """The ``frac tune`` command: every check, then the run in its claimed folder (docs/results.md)."""
    from frac.cli import limits_of, results_dir
    from frac.resources import plan

    settings = _settings(args)
    base, payloads, cases, space = settings[0], settings[3], settings[4], settings[6]
    plan(_estimate(args, base, len(space.free), len(payloads), len(cases)), limits_of(args))
    with results_dir(args, "tune", [settings[0].source]) as rd:
        return _run(args, rd.path, *settings)


def _run(args: argparse.Namespace, out_dir: Path, base: Any, base_text: str, base_point: Any, payloads: list[float],
         cases: list[Any], constraints: Any, space: Any, settings: Any) -> int:  # fmt: skip
    from frac.results_dir import json_clean, write_json_atomic, write_text_atomic
    from frac.tune.calfile import checked_calibration, rewrite, tuned_keys
    from frac.tune.params import point_of_calibration
    from frac.tune.problem import Problem
    from frac.tune.search import search

    started = time.perf_counter()

    def say(text: str) -> None:
        if not args.quiet:
            print(f"[{time.perf_counter() - started:6.1f} s] {text}", file=sys.stderr, flush=True)

    command = "frac " + " ".join(getattr(args, "argv", ["tune"]))
    doc: dict[str, Any] = {
        "generator": "frac tune", "frac_version": __version__, "complete": False, "interrupted": False,
        "command": command,
        "settings": {"base_calibration": base.source, "payloads_kg": payloads,
                     "roads": [{"road_class": c.road_class, "speed_m_per_s": c.speed_m_per_s} for c in cases],
                     "search": settings.as_dict(), "grid_points": args.grid_points,
                     "verify": None if args.no_verify else {"duration_s": args.verify_duration,
                                                            "seeds": list(range(args.verify_seeds))}},
        "space": space.as_dict(), "constraints": constraints.as_dict(), "base": base_point.as_dict(),
    }  # fmt: skip

    def write_doc() -> None:
        write_json_atomic(out_dir / "tune.json", json_clean(doc), indent=1)

    write_doc()
    problem = Problem(base, payloads, cases, constraints, args.grid_points)
    say(f"{len(problem.cars)} car(s) x {len(cases)} road(s); " + (
        f"searching {', '.join(space.free)} (population {settings.popsize * len(space.free)}, at most "
        f"{settings.maxiter} generations, then {settings.polish_iterations} SLSQP iterations)" if space.free
        else "every parameter fixed: evaluating that law"))
    result = _search_with_progress(problem, space, settings, args.quiet, search, say)
    best = result.best
    say(f"search: {result.evaluations} evaluations, {result.generations} generations, {result.seconds:.0f} s; "
        f"{result.message}")
    keys = tuned_keys(best.point, base)
    header = (f"# Tuned by `{command}` (frac {__version__}, {time.strftime('%Y-%m-%d', time.gmtime())}) from\n"
              f"# {base.source}: only the [frac] keys of docs/tuning.md were changed.\n")  # fmt: skip
    text = rewrite(base_text, keys, header)
    tuned = checked_calibration(text, keys, str(out_dir / "tuned.toml"))
    written = problem.evaluate(point_of_calibration(tuned))  # the figures of the file as written (rounded)
    write_text_atomic(out_dir / "tuned.toml", text)
    doc.update({
        "search_result": {"evaluations": result.evaluations, "generations": result.generations,
                          "seconds": result.seconds, "message": result.message, "interrupted": result.interrupted,
                          "per_generation": [{"generation": g, "evaluations": n, "seconds": t, "best_comfort": c,
                                              "best_feasible": f} for g, n, t, c, f in result.progress]},
        "winner": {"tuned_keys": keys.as_dict(), "linear": written.as_dict()},
        "candidates": [{"parameters": c.point.as_dict(), "stable": c.stable, "feasible": c.feasible,
                        "comfort": c.comfort, "worst_tyre": c.worst_tyre, "worst_travel": c.worst_travel,
                        "max_usage": c.max_usage} for c in result.history],
        "interrupted": result.interrupted,
    })  # fmt: skip
    write_doc()
    _print_winner(written, say)
    if not written.feasible:
        say("no candidate met every constraint: tuned.toml is the least violating one (see tune.json)")
    if result.interrupted:  # the best so far is written; run.json says "interrupted", exit 130
        raise KeyboardInterrupt
    frontier: list[Any] = []
    if not args.no_plot:
        if not args.no_frontier:
            from frac.tune.frontier_ref import budgets_around, frontier_points

            budgets = budgets_around(constraints.travel_rms or 1.0, constraints.tyre_load_rms or 1.0)
            frontier = frontier_points(base, cases, budgets, step=say)
            doc["frontier"] = [p.as_dict() for p in frontier]
        from frac.tune.plot import plot_pareto

        plot_pareto(out_dir / "tune_pareto.png", result.history, written, constraints, frontier,  # atomic
                    f"frac tune: {len(result.history)} candidates, {len(payloads)} car(s) x {len(cases)} road(s)")
        write_doc()
    if not args.no_verify:
        from frac.simulate import stderr_progress
        from frac.tune.verify import max_linear_error, verify

        say(f"time-domain check: {args.verify_duration:g} s x {args.verify_seeds} seed(s) per road and payload")
        td = verify(tuned, payloads, cases, duration_s=args.verify_duration, seeds=range(args.verify_seeds),
                    progress=None if args.quiet else stderr_progress)  # fmt: skip
        errors = {car: max_linear_error(written.cars[car].as_dict(), td.ratios(car)) for car in td.law}
        doc["winner"]["time_domain"] = td.as_dict()
        doc["winner"]["max_linear_vs_time_domain_ratio_difference"] = errors
        for car in td.law:
            r: dict[str, Any] = td.ratios(car)
            say(f"time domain, {car}: heave {_fmt(r['heave_acc_rms'])}, Wk {_fmt(r['heave_acc_wk_rms'])}, "
                f"tyre load (worst corner) {_fmt({k: max(v) for k, v in r['tyre_load_rms'].items()})}, "
                f"ramp {r['ramp_acc_rms']:.3f}; largest linear - time-domain ratio difference {errors[car]:.3f}")
    doc["complete"] = True
    doc["seconds"] = time.perf_counter() - started
    write_doc()
    print(f"comfort {written.comfort:.3f} x passive ({'feasible' if written.feasible else 'INFEASIBLE'}); "
          f"wrote tuned.toml, tune.json{'' if args.no_plot else ', tune_pareto.png'} to {out_dir}")
    return 0 if written.feasible else 1


def _search_with_progress(problem: Any, space: Any, settings: Any, quiet: bool, search: Any,
                          say: Any) -> Any:  # fmt: skip
    """The search with the project's progress bar (:mod:`frac.progress`) and a line every 5 generations."""
    from frac.progress import progress_bar

    bar = None if quiet or not space.free else progress_bar(f"search, {settings.maxiter} generations")

    def on_generation(gen: int, evaluations: int, best: Any) -> None:
        if bar is not None:
            bar(min(1.0, gen / settings.maxiter))
        if best is not None and (gen % 5 == 0 or gen == settings.maxiter):
            say(f"generation {gen}: {evaluations} evaluations, best comfort {best.comfort:.4f}"
                f"{'' if best.feasible else ' (none feasible yet)'}")  # fmt: skip

    result = search(problem, space, settings, on_generation)
    if bar is not None:
        bar(1.0)
    return result


def _fmt(per_road: Any) -> str:
    return ", ".join(f"{k} {v:.3f}" for k, v in per_road.items())


def _print_winner(c: Any, say: Any) -> None:
    say("winner: " + ", ".join(f"{k} {v:.4g}" for k, v in c.point.as_dict().items()))
    for car, r in c.cars.items():
        say(f"  linear, {car}: heave {_fmt(r.acc)}, Wk {_fmt(r.wk)}, tyre load (worst corner) "
            f"{_fmt({k: float(max(v)) for k, v in r.tyre.items()})}, travel (worst corner) "
            f"{_fmt({k: float(max(v)) for k, v in r.travel.items()})}, bounce {r.bounce_gain:.3f}, "
            f"tyre peak (worst) {float(max(r.tyre_peak)):.3f}, ramp {r.ramp_acc:.3f}")
