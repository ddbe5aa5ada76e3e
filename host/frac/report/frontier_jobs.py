"""The full-car LQR frontier for the report, computed beside the simulations in a worker process.

One :meth:`frac.frontier.Frontier.best_at` takes 1-7 s on the 2-core machine and the report
needs a few dozen (the frontier at passive's budget, the map's lines, each controller's
distance), while the simulations keep the other core busy. :class:`FrontierWork` therefore runs
them in a process pool (``spawn``: no state shared with the simulating process) and hands back
futures; with ``workers=0`` it computes each job at once, in this process.

Jobs are plain functions of picklable arguments (calibration, road case, budget scales,
measurements); each worker keeps one :class:`~frac.frontier.Frontier` per vehicle and road case.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any, TypeVar

from frac.calibration import Calibration
from frac.frontier.budget import BudgetPoint, Frontier, FrontierDistance, distance_to_frontier
from frac.frontier.measure import Measurement, RoadCase
from frac.frontier.spectra import RoadSpectrum

T = TypeVar("T")
_FRONTIERS: dict[tuple[object, ...], Frontier] = {}


def frontier_for(cal: Calibration, case: RoadCase) -> Frontier:
    """The frontier of ``cal``'s vehicle on ``case`` (cached per process)."""
    key = (cal.vehicle, case)
    if key not in _FRONTIERS:
        spectrum = RoadSpectrum.for_vehicle(cal.vehicle, case.road_class, case.speed_m_per_s)
        _FRONTIERS[key] = Frontier(cal, spectrum)
    return _FRONTIERS[key]


def at_scaled_budget(cal: Calibration, case: RoadCase, travel: float, tyre: float, cost: str) -> BudgetPoint:
    """The frontier point for passive's budget scaled by ``travel`` and ``tyre`` (pitch and roll ≤ passive)."""
    f = frontier_for(cal, case)
    return f.best_at(f.passive_budget.scaled(travel, tyre, 1.0), cost)


def distance(
    cal: Calibration, case: RoadCase, measured: Measurement, passive: Measurement, costs: tuple[str, ...]
) -> FrontierDistance:
    """:func:`frac.frontier.distance_to_frontier` of one measured series."""
    return distance_to_frontier(frontier_for(cal, case), measured, passive, heave_costs=costs)


class FrontierWork:
    """Frontier jobs in ``workers`` processes (0: inline); use as a context manager."""

    def __init__(self, workers: int) -> None:
        self._pool: Executor | None = None
        if workers > 0:
            self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, fn: Callable[..., T], *args: Any) -> Future[T]:
        if self._pool is not None:
            return self._pool.submit(fn, *args)
        done: Future[T] = Future()
        try:
            done.set_result(fn(*args))
        except Exception as exc:  # handed to the caller through the future, as the pool would
            done.set_exception(exc)
        return done

    def __enter__(self) -> FrontierWork:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=exc[0] is None, cancel_futures=exc[0] is not None)


def map_points(
    work: FrontierWork,
    cal: Calibration,
    cases: Sequence[RoadCase],
    travel_scales: Sequence[float],
    tyre_scales: Sequence[float],
    map_cost: str,
    costs: Sequence[str],
) -> dict[tuple[str, str, float, float], Future[BudgetPoint]]:
    """Futures of the frontier at passive's budget (every cost) and along the map's lines (``map_cost``).

    Keys ``(case key, cost, travel scale, tyre scale)``; the lines vary one scale with the other at 1.
    """
    jobs: dict[tuple[str, str, float, float], Future[BudgetPoint]] = {}
    for case in cases:
        scales = {(1.0, 1.0)} | {(t, 1.0) for t in travel_scales} | {(1.0, y) for y in tyre_scales}
        for cost in dict.fromkeys([*costs, map_cost]):
            for travel, tyre in sorted(scales) if cost == map_cost else [(1.0, 1.0)]:
                jobs[(case.key, cost, travel, tyre)] = work.submit(at_scaled_budget, cal, case, travel, tyre, cost)
    return jobs
