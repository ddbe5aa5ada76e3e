"""Monte-Carlo throughput on Dask: car-seconds simulated per wall second on 1 and 2 local workers (issue 17).

The same study (the built-in example, ``--cars`` cars per controller) runs on a LocalCluster of
1 worker, then of 2 workers; cluster start-up is excluded (a warm-up task per worker loads the
compiled kernels first), everything else (per-car road synthesis, compiled batch, metrics,
gathering) is included. Also checks the two tables are identical.

Run: .venv/bin/python benchmarks/bench_montecarlo.py [--cars 64] [--duration 5] [--chunk 16]
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time

import pandas as pd
from distributed import Client, LocalCluster

from frac.montecarlo.engine import run_study
from frac.montecarlo.run import run_chunk
from frac.montecarlo.spec import load_spec


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--cars", type=int, default=64, help="cars per controller")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated seconds per car")
    ap.add_argument("--chunk", type=int, default=16, help="cars per task")
    ap.add_argument("--controllers", default="passive,frac", help="comma-separated controllers")
    args = ap.parse_args()
    spec = dataclasses.replace(load_spec(None), cars=args.cars, duration_s=args.duration, chunk_cars=args.chunk,
                               controllers=tuple(args.controllers.split(",")))  # fmt: skip
    car_seconds = spec.cars * len(spec.controllers) * spec.duration_s
    print(f"{spec.cars} cars x {len(spec.controllers)} controllers x {spec.duration_s:g} s = {car_seconds:g} car-s, "
          f"chunks of {spec.chunk_cars}")  # fmt: skip
    print(f"{'workers':>8s} {'wall s':>8s} {'car-s / wall s':>15s} {'speed-up':>9s}")
    tables: list[pd.DataFrame] = []
    base = 0.0
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=logging.ERROR) as cluster, Client(cluster) as client:  # fmt: skip
            warm = dataclasses.replace(spec, duration_s=0.05)
            client.gather([client.submit(run_chunk, warm, None, c, i, i + 1, pure=False)
                           for c in spec.controllers for i in range(n)])  # fmt: skip
            t0 = time.perf_counter()
            tables.append(run_study(spec, scheduler=cluster.scheduler_address))
            wall = time.perf_counter() - t0
        rate = car_seconds / wall
        base = base or rate
        print(f"{n:8d} {wall:8.1f} {rate:15.0f} {rate / base:9.2f}")
    pd.testing.assert_frame_equal(tables[0], tables[1], check_exact=True)
    print("tables on 1 and 2 workers: identical")


if __name__ == "__main__":
    main()
