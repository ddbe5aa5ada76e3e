"""Simulation speed: simulated seconds per CPU second of ``simulate``, one car and a batch of 1024 (issue 17).

Every figure is taken in ONE run, best of ``--repeat``, as CPU time of this process
(``time.process_time``: one core; other processes on a shared machine do not count against it),
and is also given as a ratio to the FLOOR measured in the same run: the plant-only compiled RK4
loop (``advance_work`` on a zero road, no controller, no recording) for the same number of cars.

Targets (issue 17): one car, recording all signals: passive >= 1000x, frac-fixed >= 500x,
frac (exact Mamdani) >= 200x real time; batch of 1024 aggregate: frac-fixed and frac-dense
within 1.5x of the floor (floor / rate <= 1.5).

Run: .venv/bin/python benchmarks/bench_simulation.py [--duration 10] [--batch 1024] [--batch-duration 1]
Numba compilation and library loading are excluded by a warm-up run of each configuration.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from numba import njit

from frac.calibration import Calibration, load_calibration
from frac.plant import FullCarPlant, PlantArrays, advance_work, rk4_work
from frac.road import make_road
from frac.simulate import simulate

TARGETS_1CAR = {"passive": 1000.0, "frac-fixed": 500.0, "frac": 200.0}
TARGET_BATCH_RATIO = 1.5


@njit(cache=True)
def _plant_only(state: np.ndarray, z: np.ndarray, u: np.ndarray, h: float, substeps: int, params: PlantArrays,
                n_steps: int) -> None:  # fmt: skip
    work = rk4_work()
    for _ in range(n_steps):
        advance_work(state, z, u, h, substeps, params, work)


def _best_cpu(fn: Callable[[], None], repeat: int) -> float:
    fn()  # warm-up: numba compile / cache load, C library load
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def _floor(cal: Calibration, n_cars: int, duration_s: float, repeat: int) -> float:
    plant = FullCarPlant(cal, n_cars=n_cars)
    z = np.zeros((plant.road_points_per_step, n_cars, 4))
    u = np.zeros((n_cars, 4))
    n_steps = round(duration_s / cal.timing.control_period_s)
    cpu = _best_cpu(lambda: _plant_only(plant.state, z, u, plant.step_s, plant.substeps, plant.params, n_steps), repeat)
    return duration_s * n_cars / cpu


def _rate(cal: Calibration, controller: str, duration_s: float, n_cars: int, record: bool, repeat: int,
          loop: str = "auto") -> float:  # fmt: skip
    road = make_road("iso8608", cal.vehicle, road_class="C")
    kwargs: dict[str, object] = {} if record else {"record": None}

    def run() -> None:
        simulate(cal, controller, road, duration_s, n_cars=n_cars, loop=loop, **kwargs)  # type: ignore[arg-type]

    return duration_s * n_cars / _best_cpu(run, repeat)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per single-car run")
    ap.add_argument("--batch", type=int, default=1024, help="cars of the batch figures")
    ap.add_argument("--batch-duration", type=float, default=1.0, help="simulated seconds per batch run")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure (the best is kept)")
    ap.add_argument("--python-duration", type=float, default=1.0, help="simulated seconds of the Python-loop runs")
    args = ap.parse_args()
    cal = load_calibration()
    print(f"control rate {cal.timing.control_rate_hz:g} Hz, substeps {cal.timing.plant_substeps}, ISO C road; "
          f"CPU time of this process, best of {args.repeat}")  # fmt: skip
    floor1 = _floor(cal, 1, args.duration, args.repeat)
    print(f"\n{'run (1 car)':52s} {'x real time':>12s} {'floor/rate':>11s} {'target':>8s} {'status':>7s}")
    print(f"{'FLOOR: plant-only compiled RK4 loop':52s} {floor1:12.0f} {1.0:11.2f}")
    for controller in ("passive", "frac-fixed", "frac", "frac-dense", "frac-const-gains"):
        for record in (True, False):
            rate = _rate(cal, controller, args.duration, 1, record, args.repeat)
            target = TARGETS_1CAR.get(controller) if record else None
            status = "" if target is None else ("PASS" if rate >= target else "FAIL")
            label = f"{controller}, {'recording all signals' if record else 'no recording'}"
            tgt = f">={target:g}" if target is not None else ""
            print(f"{label:52s} {rate:12.0f} {floor1 / rate:11.2f} {tgt:>8s} {status:>7s}")
    for controller in ("passive", "frac-fixed", "frac"):
        rate = _rate(cal, controller, args.python_duration, 1, True, 1, loop="python")
        print(f"{f'{controller}, recording all, Python loop (before)':52s} {rate:12.0f} {floor1 / rate:11.2f}")

    n = args.batch
    floor_n = _floor(cal, n, args.batch_duration, args.repeat)
    print(f"\n{f'run (batch of {n}, aggregate, no recording)':52s} {'x real time':>12s} {'floor/rate':>11s}")
    print(f"{'FLOOR: plant-only compiled RK4 loop':52s} {floor_n:12.0f} {1.0:11.2f}")
    for controller in ("passive", "frac-fixed", "frac-dense", "frac"):
        rate = _rate(cal, controller, args.batch_duration, n, False, args.repeat)
        ratio = floor_n / rate
        target = controller in ("frac-fixed", "frac-dense")
        status = ("PASS" if ratio <= TARGET_BATCH_RATIO else "FAIL") if target else ""
        tgt = f"<={TARGET_BATCH_RATIO:g}" if target else ""
        print(f"{controller:52s} {rate:12.0f} {ratio:11.2f} {tgt:>8s} {status:>7s}")


if __name__ == "__main__":
    main()
