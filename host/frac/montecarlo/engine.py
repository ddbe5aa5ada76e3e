"""Schedule a study on Dask distributed and gather its table.

Default: a ``LocalCluster`` with one single-threaded worker process per core (the compiled loop
holds the GIL, so processes, not threads); ``scheduler="tcp://HOST:PORT"`` uses a running
cluster instead (its workers need this package installed). One task per (controller, chunk of
``chunk_cars`` cars); the table is sorted by (controller, car), so it does not depend on the
order tasks finish in.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from typing import Any

from frac.montecarlo.errors import MonteCarloError
from frac.montecarlo.run import run_chunk
from frac.montecarlo.spec import StudySpec
from frac.resources import Limits

#: progress(done_tasks, all_tasks, cars_done)
Progress = Callable[[int, int, int], None]


def check_scheduler(scheduler: str) -> None:
    """A scheduler address Dask can dial (``tcp://HOST:PORT``, ``tls://``), else one line."""
    if not scheduler.startswith(("tcp://", "tls://", "inproc://")):
        raise MonteCarloError(f"--scheduler must look like tcp://HOST:PORT, got {scheduler!r}")


def _client(scheduler: str | None, workers: int | None) -> Any:
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_scheduler(scheduler)
        try:
            return Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise MonteCarloError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise MonteCarloError(f"--workers must be >= 1, got {n}")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)  # fmt: skip
    return Client(cluster)


def chunks(spec: StudySpec) -> list[tuple[str, int, int]]:
    """The tasks: (controller, first car, stop car)."""
    return [(c, first, min(spec.cars, first + spec.chunk_cars))
            for c in spec.controllers for first in range(0, spec.cars, spec.chunk_cars)]  # fmt: skip


def run_study(spec: StudySpec, calibration: str | None = None, *, scheduler: str | None = None,
              workers: int | None = None, progress: Progress | None = None,
              limits: Limits | None = None) -> Any:  # fmt: skip
    """Every task of ``spec`` on Dask; returns a pandas DataFrame, one row per (controller, car)."""
    import pandas as pd
    from distributed import as_completed

    tasks = chunks(spec)
    client = _client(scheduler, workers)
    try:
        futures = [client.submit(run_chunk, spec, calibration, c, a, b, limits, pure=False) for c, a, b in tasks]
        rows: list[dict[str, Any]] = []
        for done, fut in enumerate(as_completed(futures), start=1):
            rows.extend(fut.result())
            if progress is not None:
                progress(done, len(tasks), len(rows))
    finally:
        cluster = client.cluster
        client.close()
        if cluster is not None and scheduler is None:
            cluster.close()
    table = pd.DataFrame(rows)
    order = {c: i for i, c in enumerate(spec.controllers)}
    table = table.sort_values(["controller", "car"], key=lambda s: s.map(order) if s.name == "controller" else s)
    return table.reset_index(drop=True)
