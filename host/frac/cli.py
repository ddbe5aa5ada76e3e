"""The ``frac`` command: simulate, compare and inspect the FRAC active suspension.

Every sub-command has its own ``--help``. Exit status (:data:`EXIT_CODES`): 0 done; 1 ``frac
compare`` found a difference above ``--tolerance``; 2 bad input (options, files, calibration, a
run beyond the resource limits): one line ``frac: error: ...``; 70 an internal error (a bug):
one line asking to report it, the trace with ``--debug``; 130 interrupted by SIGINT or SIGTERM,
what was done kept and marked ``interrupted`` in the folder's run.json. No command prints a
traceback otherwise. Results folders: :mod:`frac.results_dir` (docs/results.md).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
import traceback
import typing
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from frac import FracDeprecationWarning, __version__, interrupts
from frac.calibration import DEFAULT_CALIBRATION_PATH, Calibration, load_calibration

EXIT_OK = 0
EXIT_DIFFERENCE = 1
EXIT_USAGE = 2
EXIT_INTERNAL = 70  # sysexits EX_SOFTWARE
EXIT_INTERRUPTED = 130  # 128 + SIGINT, the shell's convention; SIGTERM gives the same
#: every exit status of ``frac`` and what it means (README, docs/results.md, the fuzz test)
EXIT_CODES = {
    EXIT_OK: "done",
    EXIT_DIFFERENCE: "frac compare: a difference above --tolerance",
    EXIT_USAGE: "bad input (options, files, calibration, resource limits): one line 'frac: error: ...'",
    EXIT_INTERNAL: "internal error (a bug): one line 'frac: internal error: ...'; --debug shows the trace",
    EXIT_INTERRUPTED: "interrupted by SIGINT or SIGTERM; results so far kept and marked 'interrupted'",
}

DEFAULT_COMPARISON = ("passive", "flc", "pid", "frac")


class CliError(ValueError):
    """A problem to report in one line and exit with status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (``frac simulate: error: ... (see 'frac simulate --help')``), exit 2."""

    def error(self, message: str) -> typing.NoReturn:
        text = " ".join(message.split())
        self.exit(EXIT_USAGE, f"{self.prog}: error: {text} (see '{self.prog} --help')\n")


def is_user_error(exc: BaseException) -> bool:
    """True for FRAC's own one-line errors: by the project's rule every error class of a ``frac`` module is a
    ValueError whose message is one line for the user (CalibrationError, RoadError, HilError, ...)."""
    if isinstance(exc, CliError):  # also when this module runs as __main__ (python -m frac.cli)
        return True
    return isinstance(exc, ValueError) and any(
        c.__module__ == "frac" or c.__module__.startswith("frac.") for c in type(exc).__mro__ if c is not ValueError
    )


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
    if args.sprung_mass_scale is not None:  # a body of the same shape: mass and both inertias
        for name in ("sprung_mass_scale", "pitch_inertia_scale", "roll_inertia_scale"):
            kwargs[name] = args.sprung_mass_scale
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
    g.add_argument("--sprung-mass-scale", type=float, metavar="X",
                   help="factor on the body's mass and inertias, e.g. 0.7 (30 %% lighter) or 1.3; unset: 1")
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
    from frac.calibration.limits import limit
    from frac.road import make_road

    options: dict[str, Any] = _key_values(args.road_option, "--road-option")
    if getattr(args, "speed", None) is not None:
        options["speed_m_per_s"] = args.speed
    road = make_road(args.road, cal.vehicle, **options)
    label = "--speed" if getattr(args, "speed", None) is not None else "--road-option speed_m_per_s"
    problem = limit("vehicle.speed_m_per_s").violation(label, road.speed_m_per_s)  # the calibration's own range
    if problem is not None:
        raise CliError(problem)
    if args.duration is not None:
        return road, args.duration
    try:
        return road, float(road.default_duration_s)
    except OverflowError:
        raise CliError(f"road {road.describe()} has no finite default duration: give --duration") from None


def _load(args: argparse.Namespace) -> Calibration:
    return load_calibration(args.calibration)


def _progress(label: str, quiet: bool, simulated_s: float | None = None):
    from frac.simulate import stderr_progress

    return None if quiet else stderr_progress(label, simulated_s=simulated_s)


def _finite(value: float, option: str, *, lo: float = 0.0, hi: float = math.inf, low_ok: bool = False) -> float:
    """``value`` of ``option`` if finite and in (lo, hi] (``low_ok``: [lo, hi]); else one-line CliError."""
    if not (math.isfinite(value) and (lo <= value if low_ok else lo < value) and value <= hi):
        low = "[" if low_ok else "("
        raise CliError(f"{option} must be a finite number in {low}{lo:g}, {hi:g}], got {value}")
    return value


def add_results_options(p: argparse.ArgumentParser) -> None:
    """--overwrite, --max-memory-gb and --max-hours: every command that writes a results folder."""
    from frac.resources import DEFAULT_MAX_HOURS, DEFAULT_MEMORY_FRACTION

    g = p.add_argument_group("results folder and resources (docs/results.md)")
    g.add_argument("--overwrite", action="store_true",
                   help="replace the run in a non-empty output folder: deletes only the files its run.json lists "
                        "(without it a non-empty folder is refused: one folder holds one run)")  # fmt: skip
    g.add_argument("--max-memory-gb", type=float, metavar="GB",
                   help=f"memory a run may hold, GB (default: {DEFAULT_MEMORY_FRACTION * 100:.0f}%% of this machine's "
                        "RAM); a longer recording streams to disk in the output folder, beyond that the run is "
                        "refused")  # fmt: skip
    g.add_argument("--max-hours", type=float, metavar="H",
                   help=f"refuse a run estimated to take longer, hours (default {DEFAULT_MAX_HOURS:g})")


def limits_of(args: argparse.Namespace, spill_dir: Path | None = None) -> Any:
    """The :class:`frac.resources.Limits` of --max-memory-gb / --max-hours."""
    from frac.resources import Limits

    return Limits.from_options(args.max_memory_gb, args.max_hours, spill_dir)


def results_dir(args: argparse.Namespace, command: str, calibrations: Sequence[str | Path]) -> Any:
    """The :class:`frac.results_dir.ResultsDir` of ``--out`` (claim it with ``with``, after every check)."""
    from frac.results_dir import ResultsDir

    rd = ResultsDir(args.out, command, overwrite=args.overwrite, calibrations=calibrations,
                    argv=["frac", *args.argv])  # fmt: skip
    args.results = rd
    return rd


def _note_plan(need: Any, mode: str) -> None:
    from frac.resources import describe_plan

    if mode == "disk" or need.seconds > 60:
        print(f"frac: note: {describe_plan(need, mode)}", file=sys.stderr)


# ---------------------------------------------------------------------------
# frac simulate


def _cmd_simulate(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from frac.report import metrics_table, plot_simulation, write_metrics_json, write_time_series
    from frac.resources import plan, scaled
    from frac.simulate import ALL_SIGNALS, estimate_simulation, simulate

    cal = _load(args)
    controllers = _controllers(args.controller)
    road, duration = _road_and_duration(args, cal)
    imperfections = _imperfections(args)
    limits = limits_of(args, spill_dir=args.out)
    one = estimate_simulation(cal, duration, 1, 1, ALL_SIGNALS, True)
    need = scaled(one, len(controllers), f"{len(controllers)} simulation(s) of {duration:g} s")
    mode = plan(need, limits)  # every controller's recording is kept for the plots: they share the memory
    settings = {
        "road": road.describe(),
        "duration_s": duration,
        "calibration": cal.source,
        "control_rate_hz": cal.timing.control_rate_hz,
        "imperfections": repr(imperfections) if imperfections else "none",
        "controllers_requested": controllers,
        "frac_version": __version__,
    }
    with results_dir(args, "simulate", [cal.source]) as rd:
        out_dir = rd.path
        share = replace(limits, max_memory_bytes=limits.max_memory_bytes / len(controllers),
                        spill_dir=rd.spill_dir() if mode == "disk" else None)  # fmt: skip
        _note_plan(need, mode)
        if not args.quiet:
            print(f"road {road.describe()}, {duration:g} s, controllers: {', '.join(controllers)}", file=sys.stderr)
        results = []
        metrics: dict[str, dict[str, float]] = {}
        for i, name in enumerate(controllers):
            t0 = time.perf_counter()
            result = simulate(cal, name, road, duration, imperfections=imperfections,
                              progress=_progress(name, args.quiet, duration), limits=share)  # fmt: skip
            wall = time.perf_counter() - t0
            results.append(result)
            metrics[name] = result.metrics()
            write_time_series(result, out_dir / f"timeseries_{name}", args.format)
            # rewritten after each controller: what is finished is never lost, "complete" says whether all are in
            write_metrics_json(metrics, out_dir / "metrics.json", settings, complete=i == len(controllers) - 1)
            if not args.quiet:
                print(f"  {name}: {duration / wall:.0f}x real time", file=sys.stderr)
        written = [] if args.no_plots else plot_simulation(results, out_dir)
    print(metrics_table(metrics))
    print(f"\nwrote {out_dir / 'metrics.json'}, time series ({args.format}) and {len(written)} plots to {out_dir}")
    return 0


# ---------------------------------------------------------------------------
# frac frf


#: most frequencies of a frac frf curve's first pass (one car each)
MAX_FRF_FREQUENCIES = 1000
#: most refinement passes of frac frf (each at most doubles a curve's points)
MAX_FRF_PASSES = 10


def _cmd_frf(args: argparse.Namespace) -> int:
    import numpy as np

    from frac.frf.closed_loop import EXCITATION_OUTPUTS, DwellSettings, estimate_first_pass, measure_frequency_responses
    from frac.linear_model import LinearFullCar
    from frac.report.canvas import save_figure
    from frac.report.frf_plots import Curve, frf_figure, mode_markers
    from frac.resources import plan, scaled
    from frac.results_dir import json_clean, write_json_atomic

    cal = _load(args)
    controllers = _controllers(args.controller)
    nyquist_margin = 0.1 * cal.timing.control_rate_hz  # at least 10 samples per period of the highest frequency
    _finite(args.f_min, "--f-min")
    _finite(args.f_max, "--f-max", hi=nyquist_margin)
    if args.f_max <= args.f_min:
        raise CliError(f"need 0 < --f-min < --f-max, got {args.f_min} and {args.f_max}")
    _finite(args.per_octave, "--per-octave", hi=100.0)
    if not 0 <= args.passes <= MAX_FRF_PASSES:
        raise CliError(f"--passes must be 0..{MAX_FRF_PASSES}, got {args.passes}")
    _finite(args.max_step_db, "--max-step-db", hi=100.0)
    _finite(args.max_step_deg, "--max-step-deg", hi=360.0)
    _finite(args.amplitude_m, "--amplitude-m", hi=1.0)
    _finite(args.max_road_velocity, "--max-road-velocity", hi=100.0)
    payloads = _payloads(args.payload_kg)
    settings = DwellSettings(args.amplitude_m, args.max_road_velocity)
    grid = dict(f_min_hz=args.f_min, f_max_hz=args.f_max, per_octave=args.per_octave, payloads_kg=payloads,
                refine_modes=not args.no_mode_points)  # fmt: skip
    points, first = estimate_first_pass(cal, args.excitation, settings=settings, **grid)  # type: ignore[arg-type]
    if points > MAX_FRF_FREQUENCIES:
        raise CliError(f"{points} frequencies from --f-min, --f-max and --per-octave: "
                       f"at most {MAX_FRF_FREQUENCIES}")  # fmt: skip
    limits = limits_of(args, spill_dir=None)  # the batch's signals are needed in memory for the fits
    # the first pass of every controller; refinement passes add midpoints (each batch is held to the limits too)
    plan(scaled(first, len(controllers), f"{first.what} for {len(controllers)} controller(s)"), limits)
    modes = [{"name": m.name, "damped_frequency_hz": m.damped_frequency_hz, "damping_ratio": m.damping_ratio}
             for m in LinearFullCar.from_calibration(cal).modes()]  # fmt: skip
    doc: dict[str, Any] = {
        "generator": "frac frf", "frac_version": __version__, "calibration": cal.source, "complete": False,
        "settings": {"amplitude_m": args.amplitude_m, "max_road_velocity_m_s": args.max_road_velocity,
                     "settle_s": settings.settle_s, "periods": settings.periods, "f_min_hz": args.f_min,
                     "f_max_hz": args.f_max, "per_octave": args.per_octave, "refine_modes": not args.no_mode_points,
                     "passes": args.passes, "max_step_db": args.max_step_db, "max_step_deg": args.max_step_deg,
                     "payloads_kg": payloads},
        "passive_modes": modes, "curves": [],
    }  # fmt: skip
    results: dict[str, Any] = {}
    with results_dir(args, "frf", [cal.source]) as rd:
        out_dir = rd.path
        for name in controllers:
            results[name] = measure_frequency_responses(
                cal, name, args.excitation, passes=args.passes, max_step_db=args.max_step_db,
                max_step_deg=args.max_step_deg, settings=settings, progress=_progress(name, args.quiet),
                limits=limits, **grid,  # type: ignore[arg-type]
            )  # fmt: skip
            doc["curves"] += [fr.as_dict() for fr in results[name].values()]
            write_json_atomic(out_dir / "frf.json", json_clean(doc), indent=1)
        doc["complete"] = True
        write_json_atomic(out_dir / "frf.json", json_clean(doc), indent=1)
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
    plots = "" if args.no_plots else f" and {len(args.excitation)} plots"
    print(f"\nwrote {out_dir / 'frf.json'}{plots} to {out_dir}")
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


#: most payload variants of one frac sweep (one car each, in one batch)
MAX_SWEEP_VARIANTS = 1000


def _cmd_sweep(args: argparse.Namespace) -> int:
    from dataclasses import replace

    import numpy as np

    from frac.plant import Imperfections
    from frac.report import variants_table, write_metrics_json
    from frac.resources import plan
    from frac.simulate import ALL_SIGNALS, estimate_simulation, simulate

    cal = _load(args)
    controllers = _controllers(args.controller)
    try:
        payloads = [float(v) for v in args.payload_kg.split(",")]
    except ValueError:
        raise CliError(f"--payload-kg takes comma-separated numbers, got {args.payload_kg!r}") from None
    if not 1 <= len(payloads) <= MAX_SWEEP_VARIANTS:
        raise CliError(f"--payload-kg takes 1 to {MAX_SWEEP_VARIANTS} values, got {len(payloads)}")
    for p in payloads:
        _finite(p, "--payload-kg", hi=10 * cal.vehicle.sprung_mass_kg, low_ok=True)
    variants = [Imperfections(payload_kg=p) for p in payloads]
    road, duration = _road_and_duration(args, cal)
    limits = limits_of(args, spill_dir=args.out)
    one = estimate_simulation(cal, duration, len(variants), 1, ALL_SIGNALS, False)
    # one batch in memory at a time (its metrics are kept, its signals not), one batch per controller in time
    need = replace(one, what=f"{len(controllers)} batch(es) of {len(variants)} cars over {duration:g} s",
                   seconds=one.seconds * len(controllers))  # fmt: skip
    mode = plan(need, limits)
    table: dict[str, dict[str, float]] = {}
    settings = {"road": road.describe(), "payload_kg": payloads, "controllers_requested": controllers}
    with results_dir(args, "sweep", [cal.source]) as rd:
        out_dir = rd.path
        run_limits = replace(limits, spill_dir=rd.spill_dir() if mode == "disk" else None)
        _note_plan(need, mode)
        for i, name in enumerate(controllers):
            result = simulate(cal, name, road, duration, imperfections=variants, record_diagnostics=False,
                              progress=_progress(f"{name} x{len(variants)}", args.quiet),
                              limits=run_limits)  # fmt: skip
            for j, p in enumerate(payloads):
                table[f"{name}@+{p:g}kg"] = result.metrics(j)
            write_metrics_json(table, out_dir / "sweep.json", settings, complete=i == len(controllers) - 1)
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


def _metric_value(v: object) -> float:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def _load_run_dir(path: Path, allow_incomplete: bool) -> tuple[dict[str, dict[str, float]], dict[str, Path]]:
    """Metrics and time series of a results folder; refuses one whose run.json is missing, not complete, or
    whose files changed after the run (unless ``allow_incomplete``: then a note)."""
    from frac.results_dir import MANIFEST_NAME, ResultsDirError, describe, read_manifest, verify

    metrics_file = path / "metrics.json"
    if not path.is_dir():
        raise CliError(f"{path} is not a folder")
    try:
        manifest = read_manifest(path)
    except ResultsDirError as exc:
        manifest = None
        problem = str(exc)
    else:
        problem = f"{path} has no {MANIFEST_NAME} (not written by this FRAC: unknown provenance)" if manifest is None \
            else ""  # fmt: skip
    series = {p.stem.removeprefix("timeseries_"): p for p in sorted(path.glob("timeseries_*.npz"))}
    if manifest is not None:
        if manifest["status"] != "complete":
            problem = f"{path} holds {describe(manifest)}"
        else:
            bad = verify(path, manifest, ["metrics.json", *(p.name for p in series.values())])
            problem = f"{path}: {bad[0]}" if bad else ""
    if problem:
        if not allow_incomplete:
            raise CliError(f"{problem}; --allow-incomplete compares it anyway")
        print(f"frac: note: {problem}; compared anyway (--allow-incomplete)", file=sys.stderr)
    try:
        doc = json.loads(metrics_file.read_text(encoding="utf-8"))
        raw = doc["controllers"]
        metrics = {str(n): {str(k): _metric_value(v) for k, v in m.items()} for n, m in raw.items()}
    except FileNotFoundError:
        raise CliError(f"{metrics_file} not found: not a results folder of frac simulate or frac hil") from None
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError, AttributeError):
        raise CliError(f"{metrics_file} is not a frac metrics file") from None
    return metrics, series


def _series_difference(a: Path, b: Path) -> list[str]:
    """``max |difference|`` lines of the force and bounce series of two time-series files."""
    import zipfile

    import numpy as np

    lines = []
    try:
        with np.load(a) as fa, np.load(b) as fb:
            for sig in ("force_applied_n", "bounce_m"):
                if sig in fa and sig in fb:
                    xa, xb = np.asarray(fa[sig], dtype=float), np.asarray(fb[sig], dtype=float)
                    n = min(len(xa), len(xb))
                    if xa.shape[1:] != xb.shape[1:]:
                        raise CliError(f"{sig} has shape {xa.shape} in {a} and {xb.shape} in {b}: not comparable")
                    diff = float(np.max(np.abs(xa[:n] - xb[:n]))) if n else float("nan")
                    lines.append(f"  max |difference| of {sig} over {n} samples: {diff:.6g}")
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise CliError(f"cannot read the time series {a} or {b}: {str(exc).splitlines()[0] if str(exc) else exc}") \
            from None  # fmt: skip
    return lines


def _cmd_compare(args: argparse.Namespace) -> int:
    from frac.metrics import HEADLINE_KEYS
    from frac.report import metrics_table

    if args.tolerance is not None:
        _finite(args.tolerance, "--tolerance", low_ok=True)
    left, left_series = _load_run_dir(args.a, args.allow_incomplete)
    right, right_series = _load_run_dir(args.b, args.allow_incomplete)
    from frac.pairing import pair_controllers

    pairs, notes = pair_controllers(left, right)
    if not pairs:
        raise CliError(f"no controller is in both {args.a} ({', '.join(left)}) and {args.b} ({', '.join(right)})")
    for note in notes:
        print(f"frac: note: {note}", file=sys.stderr)
    worst = 0.0
    for name, rname in pairs:
        table = {f"{name} ({args.a.name})": left[name], f"{rname} ({args.b.name})": right[rname]}
        print(metrics_table(table, HEADLINE_KEYS))
        rel = [
            abs(right[rname][k] - left[name][k]) / abs(left[name][k])
            for k in HEADLINE_KEYS
            if math.isfinite(left[name].get(k, math.nan)) and math.isfinite(right[rname].get(k, math.nan))
            and abs(left[name][k]) > 1e-9
        ]  # fmt: skip
        worst = max([worst, *rel])
        if name in left_series and rname in right_series:
            for line in _series_difference(left_series[name], right_series[rname]):
                print(line)
        print()
    print(f"largest relative difference of a headline metric: {worst * 100:.3g} %")
    if args.tolerance is not None and worst > args.tolerance:
        print(
            f"frac: error: difference {worst * 100:.3g} % exceeds --tolerance {args.tolerance * 100:g} %",
            file=sys.stderr,
        )
        return EXIT_DIFFERENCE
    return 0


# ---------------------------------------------------------------------------
# frac hil


def _cmd_hil(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from frac.hil import HilConfig, HilError, HilRunError, parse_fault, parse_tester_action, run_hil
    from frac.hil.bus import BusOptions, parse_bus_kwargs
    from frac.hil.results import hil_metrics, write_hil_results
    from frac.report import metrics_table
    from frac.sil.library import SilError

    if not 0.0 <= args.max_missed <= 100.0:
        raise CliError(f"--max-missed is a percentage 0..100, got {args.max_missed:g}")
    cal = _load(args)
    road, duration = _road_and_duration(args, cal)
    if args.external_ecu and args.ecu is not None:
        raise CliError("--ecu PATH starts frac-ecu; --external-ecu uses one already on the bus: give one of them")
    ecu_kind = "external" if args.external_ecu else ("process" if args.ecu is not None else None)
    _finite(args.response_timeout, "--response-timeout", hi=3600.0)
    if args.log_start is not None:
        _finite(args.log_start, "--log-start", low_ok=True, hi=4102444800.0)  # up to 2100-01-01
    if not args.fd:
        raise CliError("--no-fd: every frame of the contract (dbc/frac.dbc) is CAN FD; use an adapter that has it")
    try:
        bus_options = BusOptions(args.bitrate, args.data_bitrate, parse_bus_kwargs(args.bus_kwargs))
    except HilError as exc:
        raise CliError(str(exc)) from None
    xcp = _xcp_attachment(args)
    log_path = None if args.log_format == "none" else args.out / "bus"
    cfg = HilConfig(
        road=road, duration_s=duration, interface=args.interface, channel=args.channel, ecu=ecu_kind,
        bus_options=bus_options, log_start_s=args.log_start,
        ecu_path=args.ecu, reference=args.reference, timing=args.timing, time_scale=args.time_scale,
        response_timeout_s=args.response_timeout, faults=[parse_fault(f) for f in args.fault or ()],
        tester=[parse_tester_action(t) for t in args.tester or ()], imperfections=_imperfections(args),
        log_path=log_path, log_format=args.log_format, progress=_progress("hil", args.quiet, duration),
        stop=interrupts.stop_requested(), limits=limits_of(args, spill_dir=args.out),
        rt_priority=args.rt_priority, cpu=args.cpu, xcp=xcp,
    )  # fmt: skip
    mode = cfg.check(cal)  # every option, fault window and the resources, before the folder is touched
    if args.calibration is not None and cfg.resolved_ecu() == "process":
        print("frac: warning: frac-ecu runs its built-in calibration (firmware/generated); --calibration "
              "applies to the plant only", file=sys.stderr)  # fmt: skip
    with results_dir(args, "hil", [cal.source]) as rd:
        out_dir = rd.path
        if mode == "disk":
            assert cfg.limits is not None
            cfg = replace(cfg, limits=replace(cfg.limits, spill_dir=rd.spill_dir()))
        _note_plan(cfg.estimate(cal), mode)
        if not args.quiet:
            print(f"road {road.describe()}, {duration:g} s, {cfg.timing}, {cfg.interface}:{cfg.channel}, ECU "
                  f"{cfg.resolved_ecu()}", file=sys.stderr)  # fmt: skip
        try:
            result = run_hil(cal, cfg)
        except HilRunError as exc:
            if exc.partial is not None:
                write_hil_results(exc.partial, out_dir, args.format, plots=False)
                print(f"kept {exc.partial.completed_cycles} cycles of results and the bus log in {out_dir}",
                      file=sys.stderr)  # fmt: skip
            if exc.__cause__ is not None and interrupts.is_interrupt(exc.__cause__):
                raise KeyboardInterrupt from None  # the folder is marked interrupted; main(): exit 130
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
    if xcp is not None:
        _write_xcp_log(xcp, args.xcp_log, result.completed_cycles)
    log = f", bus log {result.bus_log}" if result.bus_log else ""
    print(f"wrote {out_dir / 'metrics.json'}, {out_dir / 'hil.json'}, time series ({args.format}){log} and "
          f"{sum(p.suffix == '.png' for p in written)} plots to {out_dir}")  # fmt: skip
    verdict = None if result.realtime is None else result.realtime.verdict(args.max_missed / 100.0)
    if verdict is not None:
        print(f"frac: {verdict}", file=sys.stderr)
        return 1
    return 0


def _xcp_attachment(args: argparse.Namespace) -> Any:
    """``--xcp-log FILE``: the in-process ECU's XCP slave and a DAQ list for the run (checked before the run)."""
    if args.xcp_log is None:
        return None
    import os

    from frac.xcp.client import load_key
    from frac.xcp.hil import DEFAULT_SIGNALS, XcpAttachment
    from frac.xcp.record import check_path

    check_path(args.xcp_log)
    if args.xcp_log.exists():
        raise CliError(f"{args.xcp_log} exists: choose a new file (a recording is never overwritten)")
    if args.interface != "virtual" or args.ecu is not None or args.external_ecu or args.timing != "lockstep":
        raise CliError("--xcp-log records the in-process ECU in lockstep timing (virtual bus); over vcan use "
                       "'frac xcp measure' beside the run")  # fmt: skip
    key = load_key(args.xcp_key_file) if (args.xcp_key_file or os.environ.get("FRAC_XCP_KEY")) else bytes(16)
    signals = args.xcp_signal or DEFAULT_SIGNALS
    return XcpAttachment(key=key, signals=signals)


def _write_xcp_log(xcp: Any, path: Path, cycles: int) -> None:
    from frac.xcp.record import write_recording

    for err in xcp.errors:
        print(f"frac: warning: XCP {err}", file=sys.stderr)
    if xcp.recording is None:
        raise CliError("XCP: no DAQ recording (the session failed; see the warnings)")
    n = len(xcp.recording.timestamps_us)
    write_recording(xcp.recording, path)
    print(f"XCP DAQ: {n} samples of {len(xcp.recording.signals)} signals in {cycles} control steps, wrote {path}")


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
    print(f"calibration {cal.source}: valid for every command (docs/calibration.md)")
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
    p.add_argument("--quiet", action="store_true", help="nothing on stderr but errors and warnings (no progress)")
    _add_calibration_option(p)
    _add_plant_options(p)
    add_results_options(p)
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
    p.add_argument("--quiet", action="store_true", help="nothing on stderr but errors and warnings (no progress)")
    _add_calibration_option(p)
    add_results_options(p)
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
    p.add_argument("--quiet", action="store_true", help="nothing on stderr but errors and warnings (no progress)")
    _add_calibration_option(p)
    add_results_options(p)
    p.set_defaults(func=_cmd_sweep)


def _add_compare_parser(sub: Any) -> None:
    """``frac compare``: two results folders side by side."""
    p = sub.add_parser(
        "compare",
        help="compare two results folders (simulate vs simulate, simulate vs hil)",
        description="Print the headline metrics of every controller present in both folders side by side, and the "
        "largest difference of the force and bounce time series. Exit status 1 when --tolerance is exceeded. "
        "A folder whose run.json is missing or not 'complete', or whose files changed after the run (size or "
        "SHA-256), is refused unless --allow-incomplete.",
    )
    p.add_argument("a", type=Path, metavar="DIR_A", help="first results folder (has metrics.json and run.json)")
    p.add_argument("b", type=Path, metavar="DIR_B", help="second results folder")
    p.add_argument("--tolerance", type=float, metavar="FRACTION", help="fail above this relative metric difference")
    p.add_argument("--allow-incomplete", action="store_true",
                   help="compare interrupted or failed runs, and folders without run.json, with a note")  # fmt: skip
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
    from frac.hil.bus import INTERFACES

    bus = p.add_argument_group("CAN bus (python-can; adapters and bench wiring: docs/hil.md)")
    bus.add_argument("--interface", choices=INTERFACES, default="virtual", metavar="NAME",
                     help="python-can interface: virtual, socketcan, pcan, kvaser, vector, gs_usb, slcan, ... (any of "
                          f"{', '.join(INTERFACES[3:])}), or 'config' for python-can's configuration (~/.canrc, "
                          "$CAN_INTERFACE/$CAN_CHANNEL); an adapter other than socketcan talks to the bench's ECU "
                          "(--external-ecu is implied)")  # fmt: skip
    bus.add_argument("--channel", default="vcan0",
                     help="CAN channel: vcan0/can0 (socketcan), PCAN_USBBUS1 (pcan), 0 (kvaser, vector, gs_usb), "
                          "/dev/ttyACM0 (slcan)")  # fmt: skip
    bus.add_argument("--bitrate", type=int, default=None, metavar="BIT/S",
                     help="arbitration bit rate for adapters that set it (the contract: 1000000); default: the "
                          "adapter's or the configuration's")  # fmt: skip
    bus.add_argument("--data-bitrate", type=int, default=None, metavar="BIT/S",
                     help="CAN FD data-phase bit rate (the contract: 4000000)")
    bus.add_argument("--fd", action=argparse.BooleanOptionalAction, default=True,
                     help="open the adapter in CAN FD mode; the contract's frames are CAN FD, so --no-fd is refused")
    bus.add_argument("--bus-kwargs", nargs="+", metavar="KEY=VALUE", default=None,
                     help="interface keywords passed to python-can's can.Bus, e.g. --bus-kwargs app_name=FRAC "
                          "serial=1234 (vector), sjw_abr=8 (pcan); values cast as python-can does")  # fmt: skip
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
    p.add_argument("--max-missed", type=float, default=0.1, metavar="PCT",
                   help="realtime: most deadline misses allowed, %% of cycles; more fails the run with exit 1 and a "
                        "one-line verdict, after the results are written (default: %(default)g)")  # fmt: skip
    p.add_argument("--rt-priority", type=int, default=0, metavar="N",
                   help="realtime: ask SCHED_FIFO priority N (1..99) for the plant node; said in the report when "
                        "not permitted (default: 0, not asked: on a shared machine a spinning FIFO task starves "
                        "others)")  # fmt: skip
    p.add_argument("--cpu", type=int, default=None, metavar="N",
                   help="realtime: pin the plant node to CPU N (default: not pinned)")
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
    p.add_argument("--log-start", type=float, default=None, metavar="UNIX_S",
                   help="lockstep: stamp the bus log from this wall-clock time (seconds since 1970) instead of the "
                        "run's start; two runs with the same value give byte-identical logs")  # fmt: skip
    p.add_argument("--log-format", choices=("log", "asc", "blf", "mf4", "none"), default="log",
                   help="bus log DIR/bus.<fmt>: candump .log, Vector ASC or BLF, ASAM MF4 (needs asammdf), or none; "
                        "stamped wall-clock start + simulated time")  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="nothing on stderr but errors and warnings (no progress)")
    p.add_argument("--xcp-log", type=Path, metavar="FILE", default=None,
                   help="record DAQ of the ECU over XCP during the run (in-process ECU, lockstep): FILE.mf4 "
                        "(asammdf) or FILE.csv, one sample per control step (docs/xcp.md section 11)")  # fmt: skip
    p.add_argument("--xcp-signal", action="append", metavar="NAME",
                   help="measurement to record (repeatable; default: cycle_counter and sigma, lambda, kd, rho_hat, "
                        "force_cmd of every corner; 'frac xcp list' names them)")  # fmt: skip
    p.add_argument("--xcp-key-file", type=Path, metavar="FILE",
                   help="calibration key (32 hex digits); default FRAC_XCP_KEY, else the all-zero development key")
    _add_calibration_option(p)
    _add_plant_options(p)
    add_results_options(p)
    p.set_defaults(func=_cmd_hil)


def _add_roads_parser(sub: Any) -> None:
    """``frac roads``: the road profiles and their options."""
    p = sub.add_parser("roads", help="list road profiles and their options", description="List roads and options.")
    p.set_defaults(func=_cmd_roads)


def _add_calibration_parser(sub: Any) -> None:
    """``frac calibration``: check and summarise a calibration file."""
    p = sub.add_parser("calibration", help="check a calibration file and summarise it",
                       description="Validate a calibration TOML with every check any command makes "
                                   "(docs/calibration.md): a file it accepts runs in every command. Errors name the "
                                   "key, its value and the allowed range.")  # fmt: skip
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
    from frac.montecarlo.cli import add_parser as add_montecarlo_parser
    from frac.report.cli import add_parser as add_report_parser
    from frac.robustness import add_parser as add_robustness_parser
    from frac.tune.cli import add_parser as add_tune_parser
    from frac.xcp.cli import add_parser as add_xcp_parser

    controllers_help = "; ".join(f"{k}: {v}" for k, v in CONTROLLER_HELP.items())
    parser = _Parser(
        prog="frac",
        description=(
            "FRAC: fuzzy robust-adaptive active-suspension control. Simulate the 7-DOF full car of the paper with "
            "passive, classical and FRAC controllers, measure frequency responses, sweep parameters, and inspect the "
            "CAN contract. All units SI; corners FL, FR, RL, RR."
        ),
        epilog="Run 'frac COMMAND --help' for the options of each command. Exit status: "
        + "; ".join(f"{code} {text}" for code, text in EXIT_CODES.items()) + ".",
    )
    parser.add_argument("--version", action="version", version=f"frac {__version__}")
    parser.add_argument("--debug", action="store_true", help="on an internal error, print the full Python traceback")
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
    add_montecarlo_parser(sub)
    add_report_parser(sub)
    add_tune_parser(sub)
    add_robustness_parser(sub)
    add_xcp_parser(sub)
    from frac.replay_cli import add_parser as add_replay_parser

    add_replay_parser(sub)
    from frac.help_format import use_defaults_once

    use_defaults_once(parser)  # "(default: X)" once, not after a text that already says it
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """The ``frac`` command. Returns an exit status of :data:`EXIT_CODES` (argparse's own exits: 0 for
    --help and --version, 2 for bad options). Nothing but ``--debug`` ever prints a traceback."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    previous_hook = threading.excepthook
    threading.excepthook = lambda hook_args: _thread_error(hook_args, debug)
    args: argparse.Namespace | None = None
    try:
        with interrupts.stop_on_signals(), warnings.catch_warnings():
            warnings.simplefilter("always", FracDeprecationWarning)
            warnings.showwarning = _print_deprecation
            try:
                parser = build_parser()
                args = parser.parse_args(argv)
                if not getattr(args, "command", None):
                    parser.print_help()
                    return EXIT_USAGE
                args.argv = argv
                return int(args.func(args))
            except KeyboardInterrupt:
                return _interrupted(args)
    except KeyboardInterrupt:  # a second signal while the first one was handled
        return _interrupted(args)
    except Exception as exc:
        if interrupts.is_interrupt(exc):  # the signal surfaced as a library's cleanup error (zipfile, ...)
            return _interrupted(args)
        return _failed(exc, debug)
    finally:
        threading.excepthook = previous_hook


def _interrupted(args: argparse.Namespace | None) -> int:
    from frac.progress import close_open_bars

    close_open_bars()  # the message below starts on its own line, not after half a progress bar
    which = interrupts.last_signal() or "SIGINT"
    rd = getattr(args, "results", None) if args is not None else None
    kept = f": what was done is in {rd.path}, marked 'interrupted' in its run.json" if rd is not None else ""
    print(f"frac: interrupted by {which}{kept}", file=sys.stderr)
    return EXIT_INTERRUPTED


def _failed(exc: BaseException, debug: bool) -> int:
    """One line for ``exc``: a user error or an OS error (exit 2), or an internal error (exit 70)."""
    if is_user_error(exc):
        print(f"frac: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    if isinstance(exc, OSError):
        where = getattr(exc, "filename", None)
        print(f"frac: error: {exc.strerror or _one_line(exc)}{f': {where}' if where else ''}", file=sys.stderr)
        return EXIT_USAGE
    if isinstance(exc, MemoryError):
        print("frac: error: out of memory: lower --duration or the number of cars, or --max-memory-gb "
              "(docs/results.md)", file=sys.stderr)  # fmt: skip
        return EXIT_USAGE
    if debug:
        traceback.print_exception(exc)
    print(f"frac: internal error: {type(exc).__name__}: {_one_line(exc)} - this is a bug in FRAC; please report "
          "it with the command line and 'frac --version' (rerun with --debug for the full trace)",
          file=sys.stderr)  # fmt: skip
    return EXIT_INTERNAL


def _one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _thread_error(hook_args: Any, debug: bool) -> None:
    """A background thread's exception: one line (the trace under --debug); the main thread reports the run."""
    if debug:
        traceback.print_exception(hook_args.exc_value)
    name = hook_args.thread.name if hook_args.thread is not None else "?"
    print(f"frac: internal error in thread {name}: {type(hook_args.exc_value).__name__}: "
          f"{_one_line(hook_args.exc_value)}", file=sys.stderr)  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
