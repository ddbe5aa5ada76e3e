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
import json
import math
import sys
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from frac import __version__
from frac.calibration import DEFAULT_CALIBRATION_PATH, Calibration, CalibrationError, parse_calibration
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


PLANT_CASES: tuple[PlantCase, ...] = (
    PlantCase("nominal", "nominal plant", Imperfections()),
    PlantCase("friction-100n", "100 N Coulomb friction, every damper", Imperfections(coulomb_friction_n=(100.0,) * 4)),
    PlantCase("mass+30", "sprung mass +30 %", Imperfections(sprung_mass_scale=1.3)),
    PlantCase("mass-30", "sprung mass -30 %", Imperfections(sprung_mass_scale=0.7)),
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
    """The calibration file at ``path`` (default: the packaged one) with dotted keys replaced.

    Every key must already exist in the file (a renamed key is an error, never a silent no-op).
    """
    p = path if path is not None else DEFAULT_CALIBRATION_PATH
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CalibrationError(f"cannot read calibration file {p}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise CalibrationError(f"{p}: not valid TOML: {exc}") from None
    for dotted, value in overrides.items():
        *tables, key = dotted.split(".")
        node: Any = data
        for t in tables:
            node = node.get(t) if isinstance(node, dict) else None
        if not isinstance(node, dict) or key not in node:
            raise CalibrationError(f"{p}: override '{dotted}' names no key of the calibration")
        node[key] = value
    suffix = "" if not overrides else " with " + ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    try:
        return parse_calibration(data, source=f"{p}{suffix}")
    except CalibrationError as exc:
        raise CalibrationError(f"{p}{suffix}: {exc}") from None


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


def check_request(seeds: int, duration_s: float, laws: Sequence[str]) -> None:
    """RobustnessError unless ``seeds >= 1``, ``duration_s > 0`` and ``laws`` are known and include 'full'."""
    if seeds < 1 or not 0.0 < duration_s < math.inf:
        raise RobustnessError(f"need --seeds >= 1 and a --duration > 0 s, got {seeds} and {duration_s:g}")
    unknown = [name for name in laws if name not in LAW_VARIANTS]
    if unknown or "full" not in laws:
        raise RobustnessError(f"laws must include 'full' and come from {', '.join(LAW_VARIANTS)}; got {list(laws)}")


def run_robustness(
    calibration_path: Path | None = None,
    *,
    seeds: int = DEFAULT_SEEDS,
    duration_s: float = DEFAULT_DURATION_S,
    ramp_duration_s: float | None = None,
    laws: Sequence[str] = tuple(LAW_VARIANTS),
    cases: Sequence[PlantCase] = PLANT_CASES,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
) -> dict[str, Any]:
    """Every (law variant, road, plant case): figures, % change against the same law on the nominal plant
    and, for an ablated law, % change against the full law on the same plant. Returns the JSON document."""
    from frac.road import make_road
    from frac.simulate import simulate

    check_request(seeds, duration_s, laws)
    if not cases or cases[0].key != "nominal":
        raise RobustnessError("the first plant case must be the nominal plant")
    cals = {law: calibration_with_overrides(calibration_path, LAW_VARIANTS[law]) for law in laws}  # errors first
    results: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
    roads_doc: dict[str, str] = {}
    for law, cal in cals.items():
        ramp = make_road("ramp", cal.vehicle)
        iso = [make_road("iso8608", cal.vehicle, road_class=ISO_CLASS, speed_m_per_s=ISO_SPEED_M_S, seed=s)
               for s in range(seeds)]  # fmt: skip
        runs = {
            "ramp": ([ramp] * len(cases), [c.imperfections for c in cases], ramp_duration_s or ramp.default_duration_s),
            f"iso8608-{ISO_CLASS}": (
                iso * len(cases), [c.imperfections for c in cases for _ in iso], duration_s),
        }  # fmt: skip
        roads_doc = {"ramp": ramp.describe(), f"iso8608-{ISO_CLASS}": f"{iso[0].describe()}, seeds 0..{seeds - 1}"}
        results[law] = {}
        for road_key, (roads, imps, duration) in runs.items():
            label = f"{law} {road_key} x{len(roads)}"
            controller = LAW_CONTROLLERS.get(law, CONTROLLER)
            res = simulate(cal, controller, roads, duration, imperfections=imps, record_diagnostics=False,
                           progress=progress(label) if progress else None)  # fmt: skip
            per_case = len(roads) // len(cases)
            results[law][road_key] = {
                case.key: {"figures": _figures([res.metrics(i * per_case + j) for j in range(per_case)])}
                for i, case in enumerate(cases)
            }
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
        "calibration": str(calibration_path or DEFAULT_CALIBRATION_PATH),
        "controller": CONTROLLER,
        "settings": {"seeds": seeds, "duration_s": duration_s, "roads": roads_doc, "limit_percent": LIMIT_PERCENT},
        "plant_cases": {c.key: {"label": c.label, "imperfections": repr(c.imperfections)} for c in cases},
        "law_variants": {law: {"label": LAW_LABELS[law], "controller": LAW_CONTROLLERS.get(law, CONTROLLER),
                               "overrides": LAW_VARIANTS[law]} for law in laws},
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


def _clean(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    return x


def write_outputs(doc: Mapping[str, Any], out_dir: Path) -> tuple[Path, Path]:
    """``robustness.json`` and ``robustness.md`` in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    j, md = out_dir / "robustness.json", out_dir / "robustness.md"
    j.write_text(json.dumps(_clean(dict(doc)), indent=1) + "\n", encoding="utf-8")
    md.write_text(f"# frac robustness ({doc['calibration']})\n\n" + markdown_table(doc), encoding="utf-8")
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
    p = subparsers.add_parser(
        "robustness",
        help="the law on imperfect plants (friction, ±30 %% mass, weak damper), with/without robust and adaptive terms",
        description=DESCRIPTION,
        epilog="example:\n  frac robustness --seeds 3 --duration 20 --out results/robustness\n\n"
               "The defaults take a few minutes on two cores (progress on stderr).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    p.add_argument("--calibration", type=Path, default=None, metavar="FILE",
                   help="calibration TOML (default: the packaged default.toml)")  # fmt: skip
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, metavar="N",
                   help="ISO 8608 road seeds 0..N-1, pooled (default: %(default)s)")  # fmt: skip
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help="simulated time per ISO 8608 seed, s (default: %(default)g); the ramp runs its own length")
    p.add_argument("--laws", default=",".join(LAW_VARIANTS), metavar="LIST",
                   help="law variants, comma-separated, 'full' required (default: %(default)s)")
    p.add_argument("--out", type=Path, default=Path("results/robustness"), metavar="DIR",
                   help="output folder (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """The ``frac robustness`` command."""
    from frac.simulate import stderr_progress

    laws = [name.strip() for name in args.laws.split(",") if name.strip()]
    check_request(args.seeds, args.duration, laws)
    try:  # a folder that cannot be written is found before minutes of runs, not after
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RobustnessError(f"cannot create output folder {args.out}: {exc.strerror}") from None
    started = time.perf_counter()
    doc = run_robustness(
        args.calibration, seeds=args.seeds, duration_s=args.duration, laws=laws,
        progress=None if args.quiet else stderr_progress,
    )  # fmt: skip
    try:
        j, md = write_outputs(doc, args.out)
    except OSError as exc:
        raise RobustnessError(f"cannot write to {args.out}: {exc.strerror}") from None
    print(markdown_table(doc))
    print(f"wrote {j} and {md} ({time.perf_counter() - started:.0f} s)", file=sys.stderr)
    return 0
