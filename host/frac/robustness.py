"""``frac robustness``: the law on imperfect plants, with and without its robust and adaptive terms.

Issue 9 §3 asks that the default calibration's ramp and ISO 8608 C figures change by at most 10 %
against the nominal plant when the car has 100 N of Coulomb friction in every damper, ±30 % sprung
mass or one damper at −50 % (the controller is never told), and that a table shows the same runs
with the robust term u_d and the adaptive term switched off, so that what each part contributes is
visible. This module builds those runs, pools the seeds, and writes ``robustness.json`` and
``robustness.md`` (the same table is printed). docs/robustness.md explains the cases, the ablation
mapping and the measured figures.

Batching: one :func:`frac.simulate.simulate` call per (law variant, road) runs every plant case as a
car of one batch (and every seed of the random road), so the whole harness is 2 × 5 batched runs
(four law variants and passive, which shows what the plant alone does and what the whole law adds).

Ablation, through calibration overrides only (paper eqs. 12–15, ``frac_law.py``):

* ``u_d = ρ_d sat(σ/ε_d)`` with ``ρ_d = B1 |σ| + (ψ²/γ)(e^{−γ∫|σ|} − e^{−2γ∫|σ|})`` (eq. 13):
  ``B1 = 0`` and ``ψ = 0`` make ``ρ_d ≡ 0``, hence ``u_d ≡ 0`` exactly (γ stays > 0, it divides).
* ``u_p = ρ̂ ‖Y_r‖ sat(‖Y_r‖ σ/ε_p)`` with ``dρ̂/dt = α1 ‖Y_r‖ |σ|`` (eqs. 14–15): ``α1 = 0`` and
  ``ρ̂(0) = 0`` keep ``ρ̂ ≡ 0`` (the leakage of 0 is 0), hence ``u_p ≡ 0`` exactly.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from frac import __version__
from frac.calibration import DEFAULT_CALIBRATION_PATH, Calibration, load_calibration
from frac.corners import CORNERS
from frac.plant import Imperfections

#: The issue's limit: each figure within this change against the nominal plant, %.
LIMIT_PERCENT = 10.0
DEFAULT_SEEDS = 3
DEFAULT_DURATION_S = 60.0
ISO_CLASS, ISO_SPEED_M_S = "C", 20.0
CONTROLLER = "frac"


@dataclass(frozen=True)
class PlantCase:
    """One way the real car differs from the calibration (the controller's nominal stays unchanged)."""

    key: str
    label: str
    imperfections: Imperfections


def body_scaled(scale: float) -> Imperfections:
    """A body of the same shape and mass distribution, ``scale`` times as heavy: mass and both inertias."""
    return Imperfections(sprung_mass_scale=scale, pitch_inertia_scale=scale, roll_inertia_scale=scale)


PLANT_CASES: tuple[PlantCase, ...] = (
    PlantCase("nominal", "nominal plant", Imperfections()),
    PlantCase("friction-100n", "100 N Coulomb friction, every damper", Imperfections(coulomb_friction_n=(100.0,) * 4)),
    PlantCase("mass+30", "sprung mass +30 % (and its inertias)", body_scaled(1.3)),
    PlantCase("mass-30", "sprung mass -30 % (and its inertias)", body_scaled(0.7)),
    PlantCase("damper-fl-50", "FL damper -50 %", Imperfections(damper_scale=(0.5, 1.0, 1.0, 1.0))),
)

#: Law variants: name -> calibration overrides (dotted TOML keys). See the module docstring for why.
NO_ROBUST = {"frac.B1": 0.0, "frac.psi": 0.0}
NO_ADAPTIVE = {"frac.alpha1": 0.0, "frac.rho_hat_initial": 0.0}
LAW_VARIANTS: dict[str, dict[str, float]] = {
    "full": {},
    "no-robust": NO_ROBUST,
    "no-adaptive": NO_ADAPTIVE,
    "nominal-only": {**NO_ROBUST, **NO_ADAPTIVE},
    "passive": {},
}
LAW_LABELS = {
    "full": "full law",
    "no-robust": "u_d off (B1 = psi = 0)",
    "no-adaptive": "adaptation off (alpha1 = rho_hat(0) = 0)",
    "nominal-only": "both off",
    "passive": "no controller (0 N): what the plant alone does, and what the whole law contributes",
}
#: the controller each variant runs (``frac``, the float reference, unless named here)
LAW_CONTROLLERS = {"passive": "passive"}

#: Figures per run: key -> (label, unit). Worst corner for travel and tyre load, seeds pooled.
FIGURES: dict[str, tuple[str, str]] = {
    "heave_acc_rms_m_s2": ("RMS heave acc.", "m/s²"),
    "heave_acc_wk_rms_m_s2": ("Wk RMS heave acc.", "m/s²"),
    "travel_rms_m": ("RMS travel, worst corner", "m"),
    "tyre_load_rms_ratio": ("RMS dyn. tyre load / static, worst corner", "1"),
}


class RobustnessError(ValueError):
    """A robustness run that cannot be set up as asked; one-line message."""


# ---------------------------------------------------------------------------
# calibration overrides


def calibration_with_overrides(path: Path | None, overrides: Mapping[str, float]) -> Calibration:
    """The calibration file at ``path`` (default: the packaged one) with dotted keys replaced
    (:func:`frac.calibration.load_calibration`: a key that does not exist is an error, never a no-op)."""
    return load_calibration(path, overrides)


# ---------------------------------------------------------------------------
# runs


def _figures(metrics: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """The table's figures of one case, pooled over equal-length runs (seeds): RMS of the RMS values."""

    def pooled(key: str) -> float:
        return float(np.sqrt(np.mean([m[key] ** 2 for m in metrics])))

    return {
        "heave_acc_rms_m_s2": pooled("bounce_acc_rms_m_s2"),
        "heave_acc_wk_rms_m_s2": pooled("bounce_acc_wk_rms_m_s2"),
        "travel_rms_m": max(pooled(f"deflection_rms_m_{c}") for c in CORNERS),
        "tyre_load_rms_ratio": max(pooled(f"tyre_load_rms_ratio_{c}") for c in CORNERS),
    }


def _change_percent(value: float, reference: float) -> float:
    return 100.0 * (value - reference) / abs(reference) if reference != 0.0 else math.nan


#: seeds accepted (the resource estimate bounds the run anyway; this keeps a typo from being an hour)
MAX_SEEDS = 64
#: what the figures need recorded (docs/metrics.md); the rest of the signals are not kept
RECORDED = ("bounce_m", "pitch_rad", "roll_rad", "bounce_acc_m_s2", "pitch_acc_rad_s2", "roll_acc_rad_s2",
            "deflection_m", "dynamic_tyre_force_n", "force_applied_n")  # fmt: skip


def check_request(seeds: int, duration_s: float, laws: Sequence[str]) -> list[str]:
    """The law variants in run order ('full' first); RobustnessError (one line) for a request that cannot run."""
    if not 1 <= seeds <= MAX_SEEDS or not 0.0 < duration_s < math.inf:
        raise RobustnessError(
            f"need 1 <= --seeds <= {MAX_SEEDS} and a --duration > 0 s, got {seeds} and {duration_s:g}"
        )
    unknown = [name for name in laws if name not in LAW_VARIANTS]
    if unknown or "full" not in laws:
        raise RobustnessError(f"laws must include 'full' and come from {', '.join(LAW_VARIANTS)}; got {list(laws)}")
    return ["full", *dict.fromkeys(name for name in laws if name != "full")]


@dataclass(frozen=True)
class _Batch:
    """One batched simulation: a road per car, the plant of each car, the duration."""

    roads: list[Any]
    imperfections: list[Imperfections]
    duration_s: float


def _batches(cal: Calibration, seeds: int, duration_s: float, cases: Sequence[PlantCase]) -> dict[str, _Batch]:
    from frac.road import make_road

    ramp = make_road("ramp", cal.vehicle)
    iso = [make_road("iso8608", cal.vehicle, road_class=ISO_CLASS, speed_m_per_s=ISO_SPEED_M_S, seed=s)
           for s in range(seeds)]  # fmt: skip
    return {
        "ramp": _Batch([ramp] * len(cases), [c.imperfections for c in cases], ramp.default_duration_s),
        f"iso8608-{ISO_CLASS}": _Batch(iso * len(cases), [c.imperfections for c in cases for _ in iso], duration_s),
    }


def estimate(cal: Calibration, seeds: int, duration_s: float, n_laws: int, cases: Sequence[PlantCase] = PLANT_CASES
             ) -> Any:  # fmt: skip
    """What the harness needs (:mod:`frac.resources`): the runs one after the other, one recording alive at a time."""
    from frac.resources import Estimate
    from frac.simulate import estimate_simulation

    each = [estimate_simulation(cal, b.duration_s, len(b.roads), len(b.roads), RECORDED, False)
            for b in _batches(cal, seeds, duration_s, cases).values()]  # fmt: skip
    big = max(each, key=lambda e: e.ram_bytes)
    return Estimate(f"{n_laws} x {len(each)} batched simulations ({big.n_cars} cars at most)", big.n_steps,
                    big.n_cars, big.recorded_bytes, big.road_bytes, big.other_bytes,
                    n_laws * sum(e.seconds for e in each))  # fmt: skip


def run_robustness(
    calibration_path: Path | None = None,
    *,
    seeds: int = DEFAULT_SEEDS,
    duration_s: float = DEFAULT_DURATION_S,
    laws: Sequence[str] = tuple(LAW_VARIANTS),
    cases: Sequence[PlantCase] = PLANT_CASES,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
    checkpoint: Callable[[dict[str, Any]], object] | None = None,
    limits: Any = None,
) -> dict[str, Any]:
    """Every (law variant, road, plant case): figures, % change against the same law on the nominal plant
    and, for an ablated law, % change against the full law on the same plant. Returns the JSON document;
    ``checkpoint(doc)`` gets it after each law variant (``"complete": false`` until the last)."""
    from frac.simulate import simulate

    order = check_request(seeds, duration_s, laws)
    if not cases or cases[0].key != "nominal":
        raise RobustnessError("the first plant case must be the nominal plant")
    cals = {law: calibration_with_overrides(calibration_path, LAW_VARIANTS[law]) for law in order}  # errors first
    results: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
    settings: dict[str, Any] = {"seeds": seeds, "duration_s": duration_s, "limit_percent": LIMIT_PERCENT}
    doc: dict[str, Any] = {}
    for n, (law, cal) in enumerate(cals.items(), start=1):
        batches = _batches(cal, seeds, duration_s, cases)
        settings["roads"] = {"ramp": batches["ramp"].roads[0].describe(),
                             f"iso8608-{ISO_CLASS}": f"{batches[f'iso8608-{ISO_CLASS}'].roads[0].describe()}, seeds "
                                                     f"0..{seeds - 1}"}  # fmt: skip
        results[law] = {}
        for road_key, b in batches.items():
            label = f"{law} {road_key} x{len(b.roads)}"
            res = simulate(cal, LAW_CONTROLLERS.get(law, CONTROLLER), b.roads, b.duration_s,
                           imperfections=b.imperfections, record=RECORDED, record_diagnostics=False,
                           progress=progress(label) if progress else None, limits=limits)  # fmt: skip
            per_case = len(b.roads) // len(cases)
            results[law][road_key] = {
                case.key: {"figures": _figures([res.metrics(i * per_case + j) for j in range(per_case)])}
                for i, case in enumerate(cases)
            }
            del res
        doc = _document(calibration_path, settings, cases, results, complete=n == len(cals))
        if checkpoint is not None:
            checkpoint(doc)
    return doc


def _document(
    calibration_path: Path | None,
    settings: Mapping[str, Any],
    cases: Sequence[PlantCase],
    results: dict[str, dict[str, dict[str, dict[str, Any]]]],
    *,
    complete: bool,
) -> dict[str, Any]:
    """The JSON document of the laws run so far: changes against the nominal plant and against the full law."""
    limit_ok: dict[str, bool] = {}
    for law, by_road in results.items():
        worst = 0.0
        for road_key, by_case in by_road.items():
            nominal = by_case["nominal"]["figures"]
            for case_key, entry in by_case.items():
                entry["change_vs_nominal_percent"] = {
                    k: _change_percent(v, nominal[k]) for k, v in entry["figures"].items()}  # fmt: skip
                if law != "full":
                    full = results["full"][road_key][case_key]["figures"]
                    entry["change_vs_full_law_percent"] = {
                        k: _change_percent(v, full[k]) for k, v in entry["figures"].items()}  # fmt: skip
                worst = max([worst, *(abs(x) for x in entry["change_vs_nominal_percent"].values())])
        limit_ok[law] = worst <= LIMIT_PERCENT
    return {
        "generator": "frac robustness",
        "frac_version": __version__,
        "complete": complete,
        "calibration": str(calibration_path or DEFAULT_CALIBRATION_PATH),
        "controller": CONTROLLER,
        "settings": dict(settings),
        "plant_cases": {c.key: {"label": c.label, "imperfections": repr(c.imperfections)} for c in cases},
        "law_variants": {law: {"label": LAW_LABELS[law], "controller": LAW_CONTROLLERS.get(law, CONTROLLER),
                               "overrides": LAW_VARIANTS[law]} for law in results},
        "figures": {k: {"label": lab, "unit": unit} for k, (lab, unit) in FIGURES.items()},
        "results": results,
        "within_limit": limit_ok,
    }


# ---------------------------------------------------------------------------
# table


def _cell(value: float, change: float | None) -> str:
    text = f"{value:.4g}"
    if change is None:
        return text
    flag = " **!**" if abs(change) > LIMIT_PERCENT else ""
    return f"{text} ({change:+.1f} %){flag}"


def markdown_table(doc: Mapping[str, Any]) -> str:
    """One table per road: a row per (law variant, plant case), the figures with % change vs nominal plant.

    ``**!**`` marks a change beyond the limit; a second table gives each ablation's change vs the full law.
    """
    figures = doc["figures"]
    head = "| law | plant | " + " | ".join(f"{f['label']} ({f['unit']})" for f in figures.values()) + " |"
    rule = "|---|---|" + "---|" * len(figures)
    out: list[str] = []
    results = doc["results"]
    for road_key, road_text in doc["settings"]["roads"].items():
        out += [f"### {road_key}: {road_text}", "",
                f"Change vs the same law on the nominal plant; **!** = beyond ±{doc['settings']['limit_percent']:g} %.",
                "", head, rule]  # fmt: skip
        for law, by_road in results.items():
            for case_key, entry in by_road[road_key].items():
                change = entry["change_vs_nominal_percent"]
                cells = [_cell(entry["figures"][k], None if case_key == "nominal" else change[k]) for k in figures]
                out.append(f"| {law} | {case_key} | " + " | ".join(cells) + " |")
        out.append("")
        ablations = [law for law in results if law != "full"]
        if ablations:
            out += ["What each part contributes: change of the ablated law (or of passive: the whole law) vs the "
                    "full law on the same plant.", "",
                    head, rule]  # fmt: skip
            for law in ablations:
                for case_key, entry in results[law][road_key].items():
                    vs = entry["change_vs_full_law_percent"]
                    out.append(f"| {law} | {case_key} | " + " | ".join(f"{vs[k]:+.2f} %" for k in figures) + " |")
            out.append("")
    verdicts = ", ".join(f"{law}: {'within' if ok else 'NOT within'}" for law, ok in doc["within_limit"].items())
    out.append(f"Limit ±{doc['settings']['limit_percent']:g} % on every figure and case: {verdicts}.")
    return "\n".join(out) + "\n"


def write_outputs(doc: Mapping[str, Any], out_dir: Path) -> tuple[Path, Path]:
    """``robustness.json`` and ``robustness.md`` in ``out_dir``, each written atomically (docs/results.md)."""
    from frac.results_dir import json_clean, write_json_atomic, write_text_atomic

    j = write_json_atomic(out_dir / "robustness.json", json_clean(dict(doc)), indent=1)
    title = f"# frac robustness ({doc['calibration']})" + ("" if doc.get("complete") else " — incomplete")
    md = write_text_atomic(out_dir / "robustness.md", f"{title}\n\n" + markdown_table(doc))
    return j, md


# ---------------------------------------------------------------------------
# command

DESCRIPTION = f"""\
Run the FRAC law on the limited ramp and on ISO 8608 class {ISO_CLASS} at {ISO_SPEED_M_S:g} m/s (coherent
left/right tracks, seeds pooled) for the nominal plant and each plant imperfection of issue 9: 100 N
Coulomb friction in every damper, sprung mass +30 % and -30 %, FL damper -50 % (the controller is not
told). Once with the full law, once each with the robust term u_d, the adaptation, and both switched
off through calibration overrides (u_d: B1 = psi = 0; adaptation: alpha1 = rho_hat(0) = 0), and
passive (0 N) for reference.

Reports RMS heave acceleration (unweighted and Wk), RMS travel and RMS dynamic tyre load / static load
(worst corner), each with its change against the same law on the nominal plant, flagging changes
beyond {LIMIT_PERCENT:g} %, and each ablation's change against the full law on the same plant.

Output folder: robustness.json and robustness.md (the table, also printed). See docs/robustness.md.
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``robustness`` to the ``frac`` sub-commands."""
    from frac.cli import add_results_options

    p = subparsers.add_parser(
        "robustness",
        help="the law on imperfect plants (friction, ±30 %% mass, weak damper), with/without robust and adaptive terms",
        description=DESCRIPTION,
        epilog="examples:\n  frac robustness                                   3 seeds x 60 s, every law variant\n"
               "  frac robustness --seeds 1 --duration 10 --laws full,nominal-only --out results/rob-quick\n\n"
               "The defaults take about 70 s on two cores (compiled loop; progress on stderr).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    p.add_argument("--calibration", type=Path, default=None, metavar="FILE",
                   help="calibration TOML (default: the packaged default.toml)")  # fmt: skip
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, metavar="N",
                   help=f"ISO 8608 road seeds 0..N-1, pooled, at most {MAX_SEEDS} (default: %(default)s)")  # fmt: skip
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help="simulated time per ISO 8608 seed, s (default: %(default)g); the ramp runs its own "
                        "length")  # fmt: skip
    p.add_argument("--laws", default=",".join(LAW_VARIANTS), metavar="LIST",
                   help="law variants, comma-separated, 'full' required (default: %(default)s)")  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("results/robustness"), metavar="DIR",
                   help="output folder (default: %(default)s)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_results_options(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """The ``frac robustness`` command: every check and the resource estimate, then the runs in a claimed folder."""
    from frac.cli import limits_of, results_dir
    from frac.resources import plan
    from frac.simulate import stderr_progress

    laws = check_request(args.seeds, args.duration, [n.strip() for n in args.laws.split(",") if n.strip()])
    cal = calibration_with_overrides(args.calibration, {})
    for law in laws:  # every variant's calibration must validate before the folder is touched
        calibration_with_overrides(args.calibration, LAW_VARIANTS[law])
    limits = limits_of(args)
    plan(estimate(cal, args.seeds, args.duration, len(laws)), limits)
    started = time.perf_counter()
    with results_dir(args, "robustness", [args.calibration or DEFAULT_CALIBRATION_PATH]) as rd:
        doc = run_robustness(
            args.calibration, seeds=args.seeds, duration_s=args.duration, laws=laws,
            progress=None if args.quiet else stderr_progress, checkpoint=lambda d: write_outputs(d, rd.path),
            limits=limits,
        )  # fmt: skip
        print(markdown_table(doc))
        print(f"wrote {rd.path / 'robustness.json'} and robustness.md ({time.perf_counter() - started:.0f} s)",
              file=sys.stderr)  # fmt: skip
    return 0
