"""Implementation evidence: the fixed-point law against the float one, SIL against HIL, the FAM tables, Cortex-M.

* :func:`fixed_vs_float` — the same road with ``frac`` (float reference) and ``frac-fixed`` (the C
  library through the SIL binding): largest force difference and the headline metrics' differences;
* :func:`sil_vs_hil` — a short lockstep ``frac hil`` run (in-process ECU on python-can's virtual bus,
  through :func:`frac.hil.run_hil`) against ``frac simulate --controller frac-fixed`` on the same road:
  the forces must be equal bit for bit;
* :func:`fam_table_error` — the generated 257-point Table 1 tables, looked up by the C code, against
  the exact Mamdani centroid on 100 001 inputs (max error as a share of each output's span);
* :func:`target_figures` — the last ``benchmarks/bench_target.py`` result (``build/bench_target.json``),
  if there is one.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from frac.calibration import Calibration
from frac.codegen import REPO_ROOT
from frac.metrics import HEADLINE_KEYS
from frac.road import Road
from frac.simulate import SimulationResult, simulate

#: where benchmarks/bench_target.py writes its machine-readable result (in a source checkout)
TARGET_BENCH_JSON = REPO_ROOT / "build" / "bench_target.json"
FAM_POINTS = 100_001


@dataclass(frozen=True)
class FixedVsFloat:
    """Differences of ``frac-fixed`` from ``frac`` on one road (absolute N; metrics relative, %)."""

    road: str
    duration_s: float
    max_force_difference_n: float
    peak_force_n: float
    metric_difference_percent: dict[str, float]


def fixed_vs_float(road: str, float_run: SimulationResult, fixed_run: SimulationResult) -> FixedVsFloat:
    """Compare two runs of the same road: forces sample by sample, headline metrics relative to the float run."""
    f_float = float_run.signals["force_applied_n"]
    f_fixed = fixed_run.signals["force_applied_n"]
    a, b = float_run.metrics(), fixed_run.metrics()
    diff = {}
    for k in HEADLINE_KEYS:
        if k in ("gap_loss_corners",):
            continue
        x, y = float(a.get(k, math.nan)), float(b.get(k, math.nan))
        diff[k] = 100.0 * (y - x) / abs(x) if math.isfinite(x) and math.isfinite(y) and x != 0 else math.nan
    return FixedVsFloat(
        road,
        float(float_run.t_s[-1] + float_run.control_period_s),
        float(np.max(np.abs(f_fixed - f_float))),
        float(np.max(np.abs(f_float))),
        diff,
    )


@dataclass(frozen=True)
class SilVsHil:
    """A lockstep HIL run against its SIL twin."""

    road: str
    cycles: int
    max_force_difference_n: float
    differing_cycles: int
    body_states_equal: bool
    peak_force_n: float
    cycles_without_command: int
    reference_mismatches: int
    wall_s: float


def sil_vs_hil(cal: Calibration, road: Road, duration_s: float) -> SilVsHil:
    """``frac hil`` (lockstep, in-process ECU, virtual bus) against ``frac-fixed`` in simulation, same road."""
    import time

    from frac.hil import HilConfig, run_hil

    t0 = time.perf_counter()
    hil = run_hil(cal, HilConfig(road=road, duration_s=duration_s))
    wall = time.perf_counter() - t0
    sil = simulate(cal, "frac-fixed", road, duration_s, record_diagnostics=False)
    f_hil = hil.simulation.signals["force_commanded_n"][:, 0]
    f_sil = sil.signals["force_commanded_n"][:, 0]
    n = min(len(f_hil), len(f_sil))
    equal = all(
        np.array_equal(hil.simulation.signals[k][:n], sil.signals[k][:n])
        for k in ("bounce_m", "pitch_rad", "roll_rad", "deflection_m")
    )
    return SilVsHil(
        road=road.describe(),
        cycles=hil.completed_cycles,
        max_force_difference_n=float(np.max(np.abs(f_hil[:n] - f_sil[:n]))) if n else math.nan,
        differing_cycles=int(np.count_nonzero(np.any(f_hil[:n] != f_sil[:n], axis=1))) + abs(len(f_hil) - len(f_sil)),
        body_states_equal=bool(equal),
        peak_force_n=float(np.max(np.abs(f_sil))),
        cycles_without_command=int(hil.harness.get("cycles_without_command", -1)),
        reference_mismatches=int(hil.harness.get("reference_mismatches", 0)),
        wall_s=wall,
    )


def fam_table_error(cal: Calibration) -> dict[str, float]:
    """Max |C table lookup − exact Mamdani| of each output (λ, K_D) on 100 001 inputs z ∈ [−1, 1], as a share of
    the output's span (``<name>_scale`` 0.0) or, for a flat output, of its value (``<name>_scale`` 1.0)."""
    from frac.fam import ScheduleFam
    from frac.sil.law import law_library
    from frac.sil.params import make_params

    fam = ScheduleFam.from_calibration(cal.frac.schedule)
    lib = law_library()
    params = make_params(cal)
    z_q30 = np.ascontiguousarray(np.rint(np.linspace(-1.0, 1.0, FAM_POINTS) * 2**30), dtype=np.int32)
    lam_q = np.zeros_like(z_q30)
    kd_q = np.zeros_like(z_q30)
    lib.cdll.frac_sil_fam_batch(params.address, z_q30.ctypes.data, z_q30.size, lam_q.ctypes.data, kd_q.ctypes.data)
    lam_exact, kd_exact = fam.gains_many(z_q30 / 2**30)
    lam_err, lam_scale = _relative_error(lam_q / 2**24, lam_exact)
    kd_err, kd_scale = _relative_error(kd_q / 2**14, kd_exact)
    return {
        "lambda": lam_err,
        "kd": kd_err,
        "lambda_scale": lam_scale,
        "kd_scale": kd_scale,
        "points": float(FAM_POINTS),
    }


#: an output whose span is below this share of its magnitude is flat (a calibration with one K_D for every z)
FLAT_SPAN = 1e-6


def _relative_error(table: np.ndarray, exact: np.ndarray) -> tuple[float, float]:
    """(max |table − exact| / scale, scale): the scale is the output's span, or its magnitude when the output is flat.

    Dividing by the span of a flat output (the default calibration's K_D, span ~1e-13 N s/m) would turn a
    rounding error of 1e-5 N s/m into a "relative error" of 10⁸; the report would then show a table as broken
    that is exact to its LSB. ``scale`` is reported with the figure (``span`` or ``value`` in the page).
    """
    err = float(np.max(np.abs(table - exact)))
    magnitude = float(np.max(np.abs(exact)))
    span = float(np.ptp(exact))
    if span > FLAT_SPAN * magnitude:
        return err / span, 0.0
    return (err / magnitude if magnitude > 0.0 else err), 1.0


def target_figures(path: Path = TARGET_BENCH_JSON) -> dict[str, Any] | None:
    """The last bench_target.py result (instructions, flash, RAM, stack, date), or None if it was never run here."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and "figures" in doc else None
