"""The search: scipy's differential evolution over the free parameters, constraints handled by DE itself.

``scipy.optimize.differential_evolution`` with the constraint vector of
:meth:`frac.tune.problem.Problem.evaluate` as a ``NonlinearConstraint`` (every entry ≤ 1, plus
stability): DE ranks a feasible trial above an infeasible one and two infeasible ones by their total
violation (Lampinen's rule), so there is no penalty weight to choose and the winner is feasible
whenever any candidate was. Seeded (``seed``), Latin-hypercube start, one worker, immediate
updating: a run is reproducible on any machine. The base calibration's own values of the free
parameters are deliberately not put into the start population: the result depends only on the
vehicle, the fixed values, the bounds and the settings, so a calibration tuned from the default file
is reproduced from that very file once it holds the result. DE's own polish (trust-constr) is
not used; instead the DE winner is polished by SLSQP (``polish_iterations``, finite-difference
gradients, every parameter scaled to its bounds, the constraints held with a 1e-4 margin) and the
polished point replaces it only if it is feasible and better. Measured on the default problem: DE
stalls at comfort 0.939 from generation 16 of 30; the polish takes it to 0.881 in 19 iterations
(161 evaluations).

Every evaluated candidate is kept (the Pareto plot shows them). Ctrl-C stops the search; the
best candidate so far is returned with ``interrupted = True``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import optimize
from threadpoolctl import threadpool_limits

from frac.tune.params import SearchSpace
from frac.tune.problem import UNSTABLE_USAGE, Candidate, Problem

FloatArray = NDArray[np.float64]

DEFAULT_MAXITER = 30
DEFAULT_POPSIZE = 10
DEFAULT_SEED = 1
DEFAULT_TOL = 1e-3
DEFAULT_POLISH_ITERATIONS = 60
#: margin the polish keeps from every constraint (usage <= 1 - margin), so its result is strictly feasible
POLISH_MARGIN = 1e-4

#: called after every generation with (generation, evaluations so far, best candidate so far)
GenerationCallback = Callable[[int, int, Candidate | None], None]


@dataclass(frozen=True)
class SearchSettings:
    seed: int = DEFAULT_SEED
    maxiter: int = DEFAULT_MAXITER
    popsize: int = DEFAULT_POPSIZE
    tol: float = DEFAULT_TOL
    polish_iterations: int = DEFAULT_POLISH_ITERATIONS

    def as_dict(self) -> dict[str, object]:
        return {"optimizer": "scipy.optimize.differential_evolution", "seed": self.seed, "maxiter": self.maxiter,
                "popsize": self.popsize, "tol": self.tol, "polish_slsqp_iterations": self.polish_iterations,
                "init": "latinhypercube", "strategy": "best1bin", "workers": 1, "updating": "immediate"}  # fmt: skip


@dataclass
class SearchResult:
    best: Candidate
    history: list[Candidate] = field(default_factory=list)
    generations: int = 0
    interrupted: bool = False
    message: str = ""
    seconds: float = 0.0
    #: after each generation: (generation, evaluations, seconds, best comfort, best feasible)
    progress: list[tuple[int, int, float, float, bool]] = field(default_factory=list)

    @property
    def evaluations(self) -> int:
        return len(self.history)


def better(a: Candidate, b: Candidate | None) -> bool:
    """Feasible beats infeasible; then lower comfort (feasible) or lower worst usage (infeasible)."""
    if b is None:
        return True
    if a.feasible != b.feasible:
        return a.feasible
    return a.comfort < b.comfort if a.feasible else a.max_usage < b.max_usage


def _polish(start: Candidate, space: SearchSpace, iterations: int, candidate: Callable[[FloatArray], Candidate]) -> str:
    """SLSQP from ``start`` in coordinates scaled to the bounds; every point goes through ``candidate`` (kept)."""
    lo = np.array([b[0] for b in space.bounds])
    span = np.array([b[1] - b[0] for b in space.bounds])
    values = start.point.as_dict()
    u0 = np.clip((np.array([values[n] for n in space.free]) - lo) / span, 0.0, 1.0)

    def at(u: FloatArray) -> Candidate:
        return candidate(lo + np.clip(u, 0.0, 1.0) * span)

    def objective(u: FloatArray) -> float:
        c = at(u)
        return c.comfort if c.stable and math.isfinite(c.comfort) else UNSTABLE_USAGE

    def margin(u: FloatArray) -> FloatArray:
        c = at(u)
        return 1.0 - POLISH_MARGIN - np.append(c.usage, 0.0 if c.stable else UNSTABLE_USAGE)

    before = start.comfort
    res = optimize.minimize(objective, u0, method="SLSQP", bounds=[(0.0, 1.0)] * u0.size,
                            constraints=[{"type": "ineq", "fun": margin}],
                            options={"maxiter": iterations, "ftol": 1e-6, "eps": 1e-4})  # fmt: skip
    after = at(np.asarray(res.x))
    return f"SLSQP polish ({res.nit} iterations): comfort {before:.4f} -> {after.comfort:.4f}" + (
        "" if after.feasible else " (infeasible, not taken)")


def search(problem: Problem, space: SearchSpace, settings: SearchSettings,
           on_generation: GenerationCallback | None = None) -> SearchResult:  # fmt: skip
    """Run the search (module docstring); with no free parameter, evaluate the fixed point."""
    started = time.perf_counter()
    history: list[Candidate] = []
    best: list[Candidate | None] = [None]
    cache: dict[bytes, Candidate] = {}

    def candidate(x: FloatArray) -> Candidate:
        key = np.asarray(x, dtype=np.float64).tobytes()
        if key not in cache:
            if len(cache) > 256:
                cache.clear()
            c = cache[key] = problem.evaluate(space.point(x))
            history.append(c)
            if better(c, best[0]):
                best[0] = c
        return cache[key]

    def objective(x: FloatArray) -> float:
        c = candidate(x)
        return c.comfort if math.isfinite(c.comfort) else UNSTABLE_USAGE

    def constraint(x: FloatArray) -> FloatArray:
        c = candidate(x)
        return np.append(c.usage, 0.0 if c.stable else UNSTABLE_USAGE)

    generation = [0]
    log: list[tuple[int, int, float, float, bool]] = []

    def callback(intermediate_result: optimize.OptimizeResult) -> None:
        generation[0] += 1
        b = best[0]
        if b is not None:
            log.append((generation[0], len(history), time.perf_counter() - started, b.comfort, b.feasible))
        if on_generation is not None:
            on_generation(generation[0], len(history), best[0])

    with threadpool_limits(limits=1, user_api="blas"):
        if not space.free:
            c = candidate(np.zeros(0))
            return SearchResult(c, history, 0, False, "no free parameter: the fixed point evaluated",
                                time.perf_counter() - started)  # fmt: skip
        interrupted, message = False, ""
        try:
            res = optimize.differential_evolution(
                objective, list(space.bounds), args=(), strategy="best1bin", maxiter=settings.maxiter,
                popsize=settings.popsize, tol=settings.tol, seed=settings.seed, callback=callback,
                polish=False, init="latinhypercube", updating="immediate", workers=1,
                constraints=optimize.NonlinearConstraint(constraint, -np.inf, 1.0),
            )  # fmt: skip
            message = str(res.message)
        except KeyboardInterrupt:
            interrupted, message = True, "interrupted (Ctrl-C): best candidate so far"
        if settings.polish_iterations and not interrupted and best[0] is not None:
            try:
                message += "; " + _polish(best[0], space, settings.polish_iterations, candidate)
            except KeyboardInterrupt:
                interrupted, message = True, message + "; polish interrupted (Ctrl-C): best candidate so far"
    final = best[0]
    assert final is not None
    return SearchResult(final, history, generation[0], interrupted, message, time.perf_counter() - started, log)
