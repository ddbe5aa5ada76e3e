"""Host cost of one 4-corner control step: the fixed-point C law (SIL) next to the float reference.

The C law is called through its batch entry point ``frac_sil_step_batch`` (one ctypes call per
step for all cars, raw frames in, integer newtons out) with n = 1 and n = 1024 cars; the float
reference is the numba kernel ``frac_law_step`` on the same batch sizes. Per-step cost is the
total time divided by n. Inputs are recorded sensor signals of an ISO 8608 class C run, so the
law takes its usual branches. Warm-up runs exclude numba compilation.

Run: .venv/bin/python benchmarks/bench_law.py [--steps K]
Prints measured figures only.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from frac.calibration import load_calibration
from frac.controllers.frac_law import DIAG_NAMES, MODE_FUZZY, FracLawParams, frac_law_step
from frac.road import make_road
from frac.sil.law import FixedFracController
from frac.sil.quantise import quantise_sensors, raw_to_physical
from frac.simulate import simulate


def _sensor_frames(cal, n_steps: int) -> np.ndarray:
    road = make_road("iso8608", cal.vehicle, road_class="C")
    run = simulate(cal, "frac", road, n_steps * cal.timing.control_period_s, record_diagnostics=False)
    s = run.signals
    return quantise_sensors(s["deflection_m"], s["deflection_rate_m_s"], s["upper_velocity_m_s"])[:, 0]  # (K, 4, 3)


def _c_ns_per_step(cal, frames: np.ndarray, n_cars: int) -> float:
    ctrl = FixedFracController(cal, n_cars)
    raw = np.ascontiguousarray(np.broadcast_to(frames[:, None], (frames.shape[0], n_cars, 4, 3)))
    step = ctrl.lib.cdll.frac_sil_step_batch
    ptr, out = ctrl.address, np.zeros((n_cars, 4), dtype=np.int16)
    out_ptr = out.ctypes.data
    ptrs = [raw[k].ctypes.data for k in range(raw.shape[0])]
    for p in ptrs[:50]:  # warm-up
        step(ptr, n_cars, p, out_ptr)
    t0 = time.perf_counter_ns()
    for p in ptrs:
        step(ptr, n_cars, p, out_ptr)
    return (time.perf_counter_ns() - t0) / (len(ptrs) * n_cars)


def _float_ns_per_step(cal, frames: np.ndarray, n_cars: int) -> float:
    params = FracLawParams.from_calibration(cal)
    d, r, v = (
        np.ascontiguousarray(np.broadcast_to(x[:, None], (x.shape[0], n_cars, 4))) for x in raw_to_physical(frames)
    )
    shape = (n_cars, 4)
    q, rr, b, rho, s_int, force = (np.zeros(shape) for _ in range(6))
    diag = np.zeros((*shape, len(DIAG_NAMES)))
    for k in range(50):  # warm-up and JIT
        frac_law_step(params, MODE_FUZZY, d[k], r[k], v[k], q, rr, b, rho, s_int, force, diag)
    t0 = time.perf_counter_ns()
    for k in range(d.shape[0]):
        frac_law_step(params, MODE_FUZZY, d[k], r[k], v[k], q, rr, b, rho, s_int, force, diag)
    return (time.perf_counter_ns() - t0) / (d.shape[0] * n_cars)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="control steps per measurement (n = 1)")
    ap.add_argument("--batch", type=int, default=1024, help="cars in the batch measurement")
    args = ap.parse_args()
    cal = load_calibration()
    frames = _sensor_frames(cal, args.steps)
    few = frames[: max(100, args.steps // 10)]  # the batch run repeats fewer steps
    print(f"host ns per 4-corner step (ISO 8608 C sensor frames, fuzzy mode, {args.steps} steps)")
    print(f"{'implementation':52s} {'n = 1':>10s} {f'n = {args.batch}':>11s}")
    c1, cn = _c_ns_per_step(cal, frames, 1), _c_ns_per_step(cal, few, args.batch)
    f1, fn = _float_ns_per_step(cal, frames, 1), _float_ns_per_step(cal, few, args.batch)
    print(f"{'C fixed-point, frac_sil_step_batch (ctypes, raw in/out)':52s} {c1:10.0f} {cn:11.0f}")
    print(f"{'float reference, numba frac_law_step':52s} {f1:10.0f} {fn:11.0f}")


if __name__ == "__main__":
    main()
