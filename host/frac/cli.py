"""The ``frac`` command: simulate, compare and inspect the FRAC active suspension.

Every sub-command has its own ``--help``. Errors in options, files or the calibration are
reported as one line ``frac: error: ...`` with exit status 2; results already written stay.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from frac import FracDeprecationWarning, __version__
from frac.calibration import DEFAULT_CALIBRATION_PATH, Calibration, CalibrationError, load_calibration

EXIT_USAGE = 2

DEFAULT_COMPARISON = ("passive", "flc", "pid", "frac")


class CliError(Exception):
    """A problem to report in one line and exit with status 2."""


def _user_errors() -> tuple[type[BaseException], ...]:
    from frac.controllers import ControllerError
    from frac.frf.estimators import FrfError
    from frac.frontier.errors import FrontierError
    from frac.metrics import MetricsError
    from frac.plant import PlantError
    from frac.report.cli import ReportError
    from frac.road import RoadError
    from frac.simulate import SimulationError

    return (CliError, CalibrationError, ControllerError, RoadError, SimulationError, PlantError, MetricsError, FrfError,
            FrontierError, ReportError)  # fmt: skip


# ---------------------------------------------------------------------------
# shared option parsing


def _controllers(text: str) -> list[str]:
    from frac.controllers import resolve_controller_name

    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise CliError("--controller needs at least one name")
    return [resolve_controller_name(n) for n in names]


def _print_deprecation(message, category, filename, lineno, file=None, line=None):  # type: ignore[no-untyped-def]
    """``warnings.showwarning`` for FracDeprecationWarning: one ``frac: note:`` line; others as usual."""
    if issubclass(category, FracDeprecationWarning):
        print(f"frac: note: {message} (the old name goes in the next release)", file=sys.stderr)
    else:
        _SHOW_WARNING(message, category, filename, lineno, file, line)


_SHOW_WARNING = warnings.showwarning


def _key_values(items: Sequence[str] | None, option: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or ():
        if "=" not in item:
            raise CliError(f"{option} takes KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def _corners_or_scalar(text: str, option: str) -> tuple[float, float, float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise CliError(f"{option} takes a number or four comma-separated numbers (FL,FR,RL,RR), got {text!r}") from None
    if len(values) == 1:
        values *= 4
    if len(values) != 4:
        raise CliError(f"{option} takes 1 or 4 values (FL,FR,RL,RR), got {len(values)}")
    return (values[0], values[1], values[2], values[3])


def _imperfections(args: argparse.Namespace) -> Any:
    from frac.plant import Imperfections

    kwargs: dict[str, Any] = {}
    if args.friction_n is not None:
        kwargs["coulomb_friction_n"] = _corners_or_scalar(args.friction_n, "--friction-n")
    if args.spring_scale is not None:
        kwargs["spring_scale"] = _corners_or_scalar(args.spring_scale, "--spring-scale")
    if args.damper_scale is not None:
        kwargs["damper_scale"] = _corners_or_scalar(args.damper_scale, "--damper-scale")
    if args.payload_kg:
        kwargs["payload_kg"] = args.payload_kg
        kwargs["payload_forward_m"] = args.payload_forward_m
        kwargs["payload_right_m"] = args.payload_right_m
    if not kwargs:
        return None
    try:
        return Imperfections(**kwargs)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def _add_calibration_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--calibration",
        metavar="FILE",
        type=Path,
        default=None,
        help=f"calibration TOML (vehicle, timing, gains); default: the packaged {DEFAULT_CALIBRATION_PATH.name}",
    )


def _add_plant_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "plant imperfections (robustness; the controller is not told)",
        "Values per corner take one number for all four corners or FL,FR,RL,RR.",
    )
    g.add_argument("--friction-n", metavar="N", help="Coulomb friction amplitude in each damper, N (default 0)")
    g.add_argument("--spring-scale", metavar="X", help="factor on each spring stiffness, e.g. 0.7 (default 1)")
    g.add_argument("--damper-scale", metavar="X", help="factor on each damper coefficient, e.g. 0.5 (default 1)")
    g.add_argument("--payload-kg", type=float, default=0.0, metavar="KG", help="extra sprung payload, kg (default 0)")
    g.add_argument(
        "--payload-forward-m", type=float, default=0.0, metavar="M", help="payload position ahead of the CG, m"
    )
    g.add_argument(
        "--payload-right-m", type=float, default=0.0, metavar="M", help="payload position right of the CG, m"
    )


def _add_road_options(p: argparse.ArgumentParser, *, speed: bool = True) -> None:
    from frac.road import ROAD_NAMES

    p.add_argument("--road", default="ramp", choices=ROAD_NAMES, help="road profile ('frac roads' lists options)")
    p.add_argument("--road-option", action="append", metavar="KEY=VALUE",
                   help="road option, repeatable, e.g. --road-option height_m=0.08")  # fmt: skip
    if speed:
        p.add_argument("--speed", type=float, metavar="M/S", help="vehicle speed, m/s (default: calibration, 20)")
    p.add_argument("--duration", type=float, metavar="S", help="simulated time, s (default: the road's recommendation)")


def _road_and_duration(args: argparse.Namespace, cal: Calibration) -> tuple[Any, float]:
    """The road of --road/--road-option/--speed and the simulated time (--duration or the road's own)."""
    from frac.road import make_road

    options: dict[str, Any] = _key_values(args.road_option, "--road-option")
    if getattr(args, "speed", None) is not None:
        options["speed_m_per_s"] = args.speed
    road = make_road(args.road, cal.vehicle, **options)
    return road, (args.duration if args.duration is not None else road.default_duration_s)


def _load(args: argparse.Namespace) -> Calibration:
    return load_calibration(args.calibration)


def _progress(label: str, quiet: bool):
    from frac.simulate import stderr_progress

    return None if quiet else stderr_progress(label)


def _prepare_out(path: Path) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"cannot create output folder {path}: {exc.strerror}") from None
    return path


# ---------------------------------------------------------------------------
# frac simulate


def _cmd_simulate(args: argparse.Namespace) -> int:
    from frac.report import plot_simulation, write_metrics_json, write_time_series
    from frac.simulate import simulate

    cal = _load(args)
    controllers = _controllers(args.controller)
    road, duration = _road_and_duration(args, cal)
    imperfections = _imperfections(args)
    out_dir = _prepare_out(args.out)
    settings = {
        "road": road.describe(),
        "duration_s": duration,
        "calibration": cal.source,
        "control_rate_hz": cal.timing.control_rate_hz,
        "imperfections": repr(imperfections) if imperfections else "none",
        "frac_version": __version__,
    }
    print(f"road {road.describe()}, {duration:g} s, controllers: {', '.join(controllers)}", file=sys.stderr)
    results = []
    metrics: dict[str, dict[str, float]] = {}
    for name in controllers:
        t0 = time.perf_counter()
        result = simulate(cal, name, road, duration, imperfections=imperfections, progress=_progress(name, args.quiet))
        wall = time.perf_counter() - t0
        results.append(result)
        metrics[name] = result.metrics()
        write_time_series(result, out_dir / f"timeseries_{name}", args.format)
        write_metrics_json(metrics, out_dir / "metrics.json", settings)  # rewritten after each run: nothing is lost
        if not args.quiet:
            print(f"  {name}: {duration / wall:.0f}x real time", file=sys.stderr)
    written = [] if args.no_plots else plot_simulation(results, out_dir)
    from frac.report import metrics_table

    print(metrics_table(metrics))
    print(f"\nwrote {out_dir / 'metrics.json'}, time series ({args.format}) and {len(written)} plots to {out_dir}")
    return 0


# ---------------------------------------------------------------------------
# frac frf


def _cmd_frf(args: argparse.Namespace) -> int:
    import numpy as np

    from frac.frf.closed_loop import EXCITATION_OUTPUTS, DwellSettings, measure_frequency_responses
    from frac.linear_model import LinearFullCar
    from frac.report.canvas import save_figure
    from frac.report.frf_plots import Curve, frf_figure, mode_markers

    cal = _load(args)
    controllers = _controllers(args.controller)
    if args.f_min <= 0 or args.f_max <= args.f_min:
        raise CliError(f"need 0 < --f-min < --f-max, got {args.f_min} and {args.f_max}")
    if args.amplitude_m <= 0 or args.max_road_velocity <= 0:
        raise CliError("--amplitude-m and --max-road-velocity must be > 0")
    if args.per_octave <= 0 or args.passes < 0 or args.max_step_db <= 0 or args.max_step_deg <= 0:
        raise CliError("--per-octave, --max-step-db and --max-step-deg must be > 0 and --passes >= 0")
    payloads = _payloads(args.payload_kg)
    out_dir = _prepare_out(args.out)
    settings = DwellSettings(args.amplitude_m, args.max_road_velocity)
    modes = [{"name": m.name, "damped_frequency_hz": m.damped_frequency_hz, "damping_ratio": m.damping_ratio}
             for m in LinearFullCar.from_calibration(cal).modes()]  # fmt: skip
    doc: dict[str, Any] = {
        "generator": "frac frf", "frac_version": __version__, "calibration": cal.source,
        "settings": {"amplitude_m": args.amplitude_m, "max_road_velocity_m_s": args.max_road_velocity,
                     "settle_s": settings.settle_s, "periods": settings.periods, "f_min_hz": args.f_min,
                     "f_max_hz": args.f_max, "per_octave": args.per_octave, "refine_modes": not args.no_mode_points,
                     "passes": args.passes, "max_step_db": args.max_step_db, "max_step_deg": args.max_step_deg,
                     "payloads_kg": payloads},
        "passive_modes": modes, "curves": [],
    }  # fmt: skip
    results: dict[str, Any] = {}
    for name in controllers:
        results[name] = measure_frequency_responses(
            cal, name, args.excitation, f_min_hz=args.f_min, f_max_hz=args.f_max, per_octave=args.per_octave,
            payloads_kg=payloads, refine_modes=not args.no_mode_points, passes=args.passes,
            max_step_db=args.max_step_db, max_step_deg=args.max_step_deg, settings=settings,
            progress=_progress(name, args.quiet),
        )  # fmt: skip
        doc["curves"] += [fr.as_dict() for fr in results[name].values()]
        (out_dir / "frf.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    mode_lines = mode_markers(LinearFullCar.from_calibration(cal).modes())
    for excitation in args.excitation:
        labels = EXCITATION_OUTPUTS[excitation]
        curves = [Curve.of(name if p == 0 else f"{name} +{p:g} kg", results[name][(excitation, p)])
                  for name in controllers for p in payloads]  # fmt: skip
        if not args.no_plots:
            fig = frf_figure(curves, list(labels), modes=mode_lines, columns=2)
            save_figure(fig, f"Sine-dwell response, {excitation} input (phase: lead over the road)",
                        out_dir / f"frf_{excitation}.png")  # fmt: skip
        print(f"{excitation}: peak gain of each output (dB re 1 output unit per m of road)")
        for out_name in labels:
            cells = []
            for c in curves:
                g = c.gains[out_name]
                j = int(np.argmax(g))
                cells.append(f"{c.label} {20 * np.log10(g[j]):.1f} dB @ {c.frequencies_hz[j]:.2f} Hz")
            print(f"  {out_name:28s} " + "; ".join(cells))
    print(f"\nwrote {out_dir / 'frf.json'} and plots to {out_dir}")
    return 0


def _payloads(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise CliError(f"--payload-kg takes comma-separated numbers, got {text!r}") from None
    if not values or any(not 0.0 <= v < float("inf") for v in values):
        raise CliError(f"--payload-kg takes finite payloads >= 0 kg, got {text!r}")
    return values


# ---------------------------------------------------------------------------
# frac sweep (batch robustness, figure 15)


def _cmd_sweep(args: argparse.Namespace) -> int:
    import numpy as np

    from frac.plant import Imperfections
    from frac.report import variants_table, write_metrics_json
    from frac.simulate import simulate

    cal = _load(args)
    controllers = _controllers(args.controller)
    try:
        payloads = [float(v) for v in args.payload_kg.split(",")]
    except ValueError:
        raise CliError(f"--payload-kg takes comma-separated numbers, got {args.payload_kg!r}") from None
    variants = [Imperfections(payload_kg=p) for p in payloads]
    road, duration = _road_and_duration(args, cal)
    out_dir = _prepare_out(args.out)
    table: dict[str, dict[str, float]] = {}
    for name in controllers:
        result = simulate(cal, name, road, duration, imperfections=variants, record_diagnostics=False,
                          progress=_progress(f"{name} x{len(variants)}", args.quiet))  # fmt: skip
        for i, p in enumerate(payloads):
            table[f"{name}@+{p:g}kg"] = result.metrics(i)
        write_metrics_json(table, out_dir / "sweep.json", {"road": road.describe(), "payload_kg": payloads})
    keys = ("bounce_acc_wk_rms_m_s2", "bounce_peak_m", "pitch_acc_rms_rad_s2", "deflection_peak_m_max",
            "force_peak_n_max")  # fmt: skip
    print(variants_table(table, keys))
    spread = {
        name: np.ptp([table[f"{name}@+{p:g}kg"]["bounce_acc_wk_rms_m_s2"] for p in payloads]) for name in controllers
    }
    print("\nspread of Wk-weighted bounce acc. over payloads (m/s²): "
          + ", ".join(f"{k} {v:.3g}" for k, v in spread.items()))  # fmt: skip
    print(f"wrote {out_dir / 'sweep.json'}")
    return 0


# ---------------------------------------------------------------------------
# frac compare


def _load_run_dir(path: Path) -> tuple[dict[str, dict[str, float]], dict[str, Path]]:
    metrics_file = path / "metrics.json"
    try:
        doc = json.loads(metrics_file.read_text(encoding="utf-8"))
        metrics = doc["controllers"]
    except FileNotFoundError:
        raise CliError(f"{metrics_file} not found: not a results folder of frac simulate or frac hil") from None
    except (json.JSONDecodeError, KeyError, TypeError):
        raise CliError(f"{metrics_file} is not a frac metrics file") from None
    series = {p.stem.removeprefix("timeseries_"): p for p in path.glob("timeseries_*.npz")}
    return metrics, series


def _cmd_compare(args: argparse.Namespace) -> int:
    import numpy as np

    from frac.metrics import HEADLINE_KEYS
    from frac.report import metrics_table

    left, left_series = _load_run_dir(args.a)
    right, right_series = _load_run_dir(args.b)
    common = [name for name in left if name in right]
    if not common:
        raise CliError(f"no controller is in both {args.a} and {args.b}")
    worst = 0.0
    for name in common:
        table = {f"{name} ({args.a.name})": left[name], f"{name} ({args.b.name})": right[name]}
        print(metrics_table(table, HEADLINE_KEYS))
        rel = [
            abs(right[name][k] - left[name][k]) / abs(left[name][k])
            for k in HEADLINE_KEYS
            if isinstance(left[name].get(k), (int, float)) and isinstance(right[name].get(k), (int, float))
            and abs(left[name][k]) > 1e-9
        ]  # fmt: skip
        worst = max([worst, *rel])
        if name in left_series and name in right_series:
            with np.load(left_series[name]) as fa, np.load(right_series[name]) as fb:
                for sig in ("force_applied_n", "bounce_m"):
                    if sig in fa and sig in fb:
                        n = min(len(fa[sig]), len(fb[sig]))
                        diff = float(np.max(np.abs(fa[sig][:n] - fb[sig][:n]))) if n else float("nan")
                        print(f"  max |difference| of {sig} over {n} samples: {diff:.6g}")
        print()
    print(f"largest relative difference of a headline metric: {worst * 100:.3g} %")
    if args.tolerance is not None and worst > args.tolerance:
        print(
            f"frac: error: difference {worst * 100:.3g} % exceeds --tolerance {args.tolerance * 100:g} %",
            file=sys.stderr,
        )
        return 1
    return 0


# ---------------------------------------------------------------------------
# frac hil


def _cmd_hil(args: argparse.Namespace) -> int:
    import signal

    from frac.hil import HilConfig, HilError, HilRunError, parse_fault, parse_tester_action, run_hil
    from frac.hil.results import hil_metrics, write_hil_results
    from frac.report import metrics_table
    from frac.sil.library import SilError

    stop = threading.Event()

    def on_sigterm(signum: int, frame: object) -> None:
        stop.set()  # checked every cycle, in case the interrupt below lands where it is swallowed
        raise KeyboardInterrupt

    cal = _load(args)
    road, duration = _road_and_duration(args, cal)
    if args.external_ecu and args.ecu is not None:
        raise CliError("--ecu PATH starts frac-ecu; --external-ecu uses one already on the bus: give one of them")
    ecu_kind = "external" if args.external_ecu else ("process" if args.ecu is not None else None)
    out_dir = _prepare_out(args.out)
    try:
        cfg = HilConfig(
            road=road, duration_s=duration, interface=args.interface, channel=args.channel, ecu=ecu_kind,
            ecu_path=args.ecu, reference=args.reference, timing=args.timing, time_scale=args.time_scale,
            response_timeout_s=args.response_timeout, faults=[parse_fault(f) for f in args.fault or ()],
            tester=[parse_tester_action(t) for t in args.tester or ()], imperfections=_imperfections(args),
            log_path=None if args.log_format == "none" else out_dir / "bus", log_format=args.log_format,
            progress=_progress("hil", args.quiet), stop=stop,
        )  # fmt: skip
        cfg.check()
        if args.calibration is not None and cfg.resolved_ecu() == "process":
            print("frac: warning: frac-ecu runs its built-in calibration (firmware/generated); --calibration "
                  "applies to the plant only", file=sys.stderr)  # fmt: skip
        print(f"road {road.describe()}, {duration:g} s, {cfg.timing}, {cfg.interface}:{cfg.channel}, ECU "
              f"{cfg.resolved_ecu()}", file=sys.stderr)  # fmt: skip
        previous = signal.signal(signal.SIGTERM, on_sigterm)
        try:
            result = run_hil(cal, cfg)
        finally:
            signal.signal(signal.SIGTERM, previous)
    except HilRunError as exc:
        if exc.partial is not None:
            write_hil_results(exc.partial, out_dir, args.format, plots=False)
            print(f"kept {exc.partial.completed_cycles} cycles of results and the bus log in {out_dir}",
                  file=sys.stderr)  # fmt: skip
        if isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from None  # main(): "frac: interrupted", exit 130
        raise CliError(str(exc)) from None
    except (HilError, SilError) as exc:
        raise CliError(str(exc)) from None
    written = write_hil_results(result, out_dir, args.format, plots=not args.no_plots)
    print(metrics_table({result.simulation.controller: hil_metrics(result)}))
    h = result.harness
    print(f"\n{result.completed_cycles} cycles: {h['actuator_commands']} ActuatorCmd, {len(result.status)} status "
          f"frames, {h['cycles_without_command']} cycles without a command, "
          f"{h['actuator_rejected']} commands rejected")  # fmt: skip
    if result.reference_counters:
        print(f"reference ECU: {h['reference_mismatches']} mismatching frames"
              + (f" (first: {result.first_mismatch})" if result.first_mismatch else ""))  # fmt: skip
    for fault in result.faults:
        print(f"fault {fault['fault']}: {fault['affected']} frames/cycles affected")
    if result.realtime is not None:
        print("\n".join(result.realtime.lines()))
    log = f", bus log {result.bus_log}" if result.bus_log else ""
    print(f"wrote {out_dir / 'metrics.json'}, {out_dir / 'hil.json'}, time series ({args.format}){log} and "
          f"{sum(p.suffix == '.png' for p in written)} plots to {out_dir}")  # fmt: skip
    return 0


# ---------------------------------------------------------------------------
# small inspection commands


def _cmd_roads(args: argparse.Namespace) -> int:
    from frac.road import ROAD_NAMES, ROAD_SUMMARIES, road_options

    for name in ROAD_NAMES:
        print(f"{name}: {ROAD_SUMMARIES.get(name, '')}")
        for opt in road_options(name):
            default = "from calibration" if opt.default is None else opt.default
            unit = f" [{opt.unit}]" if opt.unit else ""
            print(f"    {opt.name}{unit} = {default}: {opt.help}")
    return 0


def _cmd_calibration(args: argparse.Namespace) -> int:
    cal = _load(args)
    v = cal.vehicle
    print(f"calibration {cal.source}: valid")
    print(f"  sprung mass {v.sprung_mass_kg:g} kg, speed {v.speed_m_per_s:g} m/s")
    print(f"  control rate {cal.timing.control_rate_hz:g} Hz, actuator limit {cal.actuator.force_limit_n:g} N")
    share = ", ".join(f"{m:.1f}" for m in cal.frac.nominal_mass_kg)
    print(f"  nominal corner masses M0 (FL, FR, RL, RR): {share} kg")
    return 0


def _cmd_busload(args: argparse.Namespace) -> int:
    from frac.busload import busload_report

    print(busload_report(args.dbc) if args.dbc else busload_report())
    return 0


# ---------------------------------------------------------------------------
# parser


def _add_simulate_parser(sub: Any, controllers_help: str) -> None:
    """``frac simulate``: closed-loop time simulations of the chosen controllers."""
    p = sub.add_parser(
        "simulate",
        help="closed-loop time simulation comparing controllers (plots, time series, metrics)",
        description=(
            "Simulate the full car over a road with each controller in turn and compare ride and handling figures. "
            "Writes DIR/metrics.json, DIR/timeseries_<controller>.npz (or .csv), PNG plots of body motion, "
            "deflections, actuator forces and tyre loads, and prints a comparison table (change vs passive in %)."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--controller", default=",".join(DEFAULT_COMPARISON),
                   help=f"comma-separated controllers to compare. {controllers_help}")  # fmt: skip
    _add_road_options(p)
    p.add_argument("--out", type=Path, default=Path("results/simulate"), metavar="DIR", help="output folder")
    p.add_argument("--format", choices=("npz", "csv"), default="npz", help="time-series file format")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    _add_calibration_option(p)
    _add_plant_options(p)
    p.set_defaults(func=_cmd_simulate)


def _add_frf_parser(sub: Any) -> None:
    """``frac frf``: sine-dwell frequency responses."""
    p = sub.add_parser(
        "frf",
        help="frequency responses by sine dwell (paper figures 11-14)",
        description=(
            "Measure closed-loop frequency responses: one sine-dwell simulation per frequency (run together as "
            "batches), gain (dB) and phase (lead over the front-left road input) of each output fitted on the steady "
            "state. The grid adapts: a log skeleton, points across the passive car's modes, then midpoints where the "
            "curves step by more than --max-step-db / --max-step-deg. Nonlinear controllers have no transfer "
            "function: the amplitude is part of the result. Road amplitude A(f) = min(A0, vmax/(2 pi f)). Writes "
            "DIR/frf.json (every curve: frequencies, gain, gain_db, phase_deg, distortion) and DIR/frf_<input>.png."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--controller", default="passive,flc,frac", help="comma-separated controllers")
    p.add_argument("--excitation", nargs="+", default=["heave", "pitch", "roll"], choices=["heave", "pitch", "roll"],
                   help="input patterns: heave (bounce, tyre loads), pitch, roll")  # fmt: skip
    p.add_argument("--f-min", type=float, default=0.5, metavar="HZ", help="lowest frequency")
    p.add_argument("--f-max", type=float, default=20.0, metavar="HZ", help="highest frequency")
    p.add_argument("--per-octave", type=float, default=6.0, metavar="N",
                   help="frequencies per octave of the log skeleton of the grid")  # fmt: skip
    p.add_argument("--no-mode-points", action="store_true",
                   help="do not add points across the passive car's modes (±ζ around each damped frequency)")
    p.add_argument("--passes", type=int, default=1, metavar="N",
                   help="refinement passes: midpoints where neighbouring points differ by more than --max-step-db "
                        "or --max-step-deg on any output")  # fmt: skip
    p.add_argument("--max-step-db", type=float, default=1.0, metavar="DB", help="refinement threshold on the gain")
    p.add_argument("--max-step-deg", type=float, default=10.0, metavar="DEG", help="refinement threshold on the phase")
    p.add_argument("--payload-kg", default="0", metavar="LIST",
                   help="sprung payloads at the centre of gravity, kg, comma-separated (figure 15: e.g. 0,150,300); "
                        "the controller is not told")  # fmt: skip
    p.add_argument("--amplitude-m", type=float, default=0.01, metavar="M", help="road amplitude A0 at low frequency")
    p.add_argument("--max-road-velocity", type=float, default=0.1, metavar="M/S",
                   help="cap on road velocity amplitude 2 pi f A")  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("results/frf"), metavar="DIR", help="output folder")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    _add_calibration_option(p)
    p.set_defaults(func=_cmd_frf)


def _add_sweep_parser(sub: Any) -> None:
    """``frac sweep``: one batch run over sprung-mass payloads."""
    p = sub.add_parser(
        "sweep",
        help="robustness sweep over sprung-mass payloads in one batch run (paper figure 15)",
        description="Run each controller on a batch of cars that differ in payload (the controller is not told).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--controller", default="passive,frac", help="comma-separated controllers")
    p.add_argument("--payload-kg", default="0,100,200,300,400", metavar="LIST", help="payloads, kg, comma-separated")
    _add_road_options(p, speed=False)
    p.add_argument("--out", type=Path, default=Path("results/sweep"), metavar="DIR", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    _add_calibration_option(p)
    p.set_defaults(func=_cmd_sweep)


def _add_compare_parser(sub: Any) -> None:
    """``frac compare``: two results folders side by side."""
    p = sub.add_parser(
        "compare",
        help="compare two results folders (simulate vs simulate, simulate vs hil)",
        description="Print the headline metrics of every controller present in both folders side by side, and the "
        "largest difference of the force and bounce time series. Exit status 1 when --tolerance is exceeded.",
    )
    p.add_argument("a", type=Path, metavar="DIR_A", help="first results folder (has metrics.json)")
    p.add_argument("b", type=Path, metavar="DIR_B", help="second results folder")
    p.add_argument("--tolerance", type=float, metavar="FRACTION", help="fail above this relative metric difference")
    p.set_defaults(func=_cmd_compare)


def _add_hil_parser(sub: Any) -> None:
    """``frac hil``: the simulated car on a CAN FD bus against the ECU."""
    p = sub.add_parser(
        "hil",
        help="hardware-in-the-loop run: the simulated car on a CAN FD bus against the FRAC ECU",
        description=(
            "Run the full car as the sensor and actuator nodes of a CAN FD bus (dbc/frac.dbc) against the FRAC ECU. "
            "Default: python-can's virtual bus with the ECU's C application loaded in-process (no kernel CAN "
            "needed). --interface socketcan --channel vcan0 starts frac-ecu (or uses --external-ecu). Lockstep "
            "timing is deterministic (bit-identical forces to 'frac simulate --controller frac-fixed'); realtime runs "
            "on the wall clock and reports latency, jitter and deadline misses. Writes DIR/metrics.json, "
            "DIR/timeseries_frac-fixed.npz (same layout as 'frac simulate': 'frac compare' works), DIR/hil.json "
            "(counters, faults, timing), plots and the bus log DIR/bus.log. Faults and tester actions: docs/hil.md."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--interface", choices=("virtual", "socketcan"), default="virtual", help="python-can interface")
    p.add_argument("--channel", default="vcan0", help="CAN channel (socketcan: a CAN FD interface, mtu 72)")
    p.add_argument("--ecu", type=Path, metavar="PATH", default=None,
                   help="frac-ecu binary to start (socketcan); default there: FRAC_ECU or the CMake build's "
                        "build/host/firmware/ports/linux/frac-ecu, built on demand")  # fmt: skip
    p.add_argument("--external-ecu", action="store_true", help="talk to an ECU already on the bus (e.g. a board)")
    p.add_argument("--reference", action=argparse.BooleanOptionalAction, default=None,
                   help="mirror the ECU with the in-process reference ECU (exact frame counts, mismatch check); "
                        "default: on for a started frac-ecu, off for --external-ecu")  # fmt: skip
    p.add_argument("--timing", choices=("lockstep", "realtime"), default="lockstep",
                   help="lockstep: wait for each cycle's answer (deterministic); realtime: absolute wall-clock "
                        "deadlines at the control rate")  # fmt: skip
    p.add_argument("--time-scale", type=float, default=1.0, metavar="X",
                   help="realtime: wall-clock rate = control rate x X (0.1: ten times slower)")  # fmt: skip
    p.add_argument("--response-timeout", type=float, default=2.0, metavar="S",
                   help="longest wait for the ECU's answer to a cycle, s (then: error naming the cycle)")  # fmt: skip
    p.add_argument("--tester", action="append", metavar="T:ACTION",
                   help="tester action at T s, repeatable: T:mode=passive|constant-gains|fuzzy, T:reset, "
                        "T:mode=fuzzy,reset")  # fmt: skip
    p.add_argument("--fault", action="append", metavar="KIND:OPTS",
                   help="fault injection, repeatable, e.g. drop:corner=FL,t=1.0-1.5; kinds: drop delay duplicate "
                        "bad_crc frozen_counter wrong_dlc out_of_range sensor_fault freeze flood ecu_kill; attacks: "
                        "rate_flood forged_sensor implausible forged_command replay masquerade")  # fmt: skip
    _add_road_options(p)
    p.add_argument("--out", type=Path, default=Path("results/hil"), metavar="DIR", help="output folder")
    p.add_argument("--format", choices=("npz", "csv"), default="npz", help="time-series file format")
    p.add_argument("--log-format", choices=("log", "asc", "blf", "none"), default="log",
                   help="bus log DIR/bus.<fmt>: candump .log, Vector ASC or BLF, or none")  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    _add_calibration_option(p)
    _add_plant_options(p)
    p.set_defaults(func=_cmd_hil)


def _add_roads_parser(sub: Any) -> None:
    """``frac roads``: the road profiles and their options."""
    p = sub.add_parser("roads", help="list road profiles and their options", description="List roads and options.")
    p.set_defaults(func=_cmd_roads)


def _add_calibration_parser(sub: Any) -> None:
    """``frac calibration``: check and summarise a calibration file."""
    p = sub.add_parser("calibration", help="check a calibration file and summarise it",
                       description="Validate a calibration TOML; errors name the key.")  # fmt: skip
    _add_calibration_option(p)
    p.set_defaults(func=_cmd_calibration)


def _add_busload_parser(sub: Any) -> None:
    """``frac busload``: worst-case bus load of the DBC."""
    p = sub.add_parser(
        "busload",
        help="worst-case CAN bus load of the DBC",
        description="Worst-case bit-stuffed frame lengths and bus load per message of the DBC.",
    )
    p.add_argument("--dbc", type=Path, default=None, metavar="FILE", help="DBC file (default: the repository's)")
    p.set_defaults(func=_cmd_busload)


def build_parser() -> argparse.ArgumentParser:
    """The ``frac`` parser: one sub-parser per command (``_add_<command>_parser``)."""
    from frac.controllers import CONTROLLER_HELP
    from frac.frontier.cli import add_parser as add_frontier_parser
    from frac.report.cli import add_parser as add_report_parser

    controllers_help = "; ".join(f"{k}: {v}" for k, v in CONTROLLER_HELP.items())
    parser = argparse.ArgumentParser(
        prog="frac",
        description=(
            "FRAC: fuzzy robust-adaptive active-suspension control. Simulate the 7-DOF full car of the paper with "
            "passive, classical and FRAC controllers, measure frequency responses, sweep parameters, and inspect the "
            "CAN contract. All units SI; corners FL, FR, RL, RR."
        ),
        epilog="Run 'frac COMMAND --help' for the options of each command.",
    )
    parser.add_argument("--version", action="version", version=f"frac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    _add_simulate_parser(sub, controllers_help)
    _add_frf_parser(sub)
    _add_sweep_parser(sub)
    _add_compare_parser(sub)
    _add_hil_parser(sub)
    _add_roads_parser(sub)
    _add_calibration_parser(sub)
    _add_busload_parser(sub)
    add_frontier_parser(sub)
    add_report_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_USAGE
    with warnings.catch_warnings():
        warnings.simplefilter("always", FracDeprecationWarning)
        warnings.showwarning = _print_deprecation
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("frac: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # one line for every user-facing error; real bugs still show a traceback
        if isinstance(exc, _user_errors()):
            print(f"frac: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, OSError):
            print(
                f"frac: error: {exc.strerror or exc}: {getattr(exc, 'filename', '') or ''}".rstrip(": "),
                file=sys.stderr,
            )
            return EXIT_USAGE
        raise


if __name__ == "__main__":
    sys.exit(main())
