"""Each car's parameters, drawn from its own stream ``numpy.random.default_rng((seed, car))``.

A car's draw depends only on the master seed and its index, never on the chunk it runs in or the
worker that runs it: that is what makes 1 worker and N workers give identical tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from frac.corners import CORNERS
from frac.montecarlo.spec import PARAMETERS, StudySpec
from frac.plant import Imperfections


@dataclass(frozen=True)
class CarDraw:
    """One car: its index, the sampled parameters (per-corner ones as 4-tuples) and its road seed."""

    car: int
    values: dict[str, Any]
    road_seed: int

    def imperfections(self) -> Imperfections:
        v = self.values
        return Imperfections(
            sprung_mass_scale=v["sprung_mass_scale"],
            pitch_inertia_scale=v["pitch_inertia_scale"],
            roll_inertia_scale=v["roll_inertia_scale"],
            spring_scale=v["spring_scale"],
            damper_scale=v["damper_scale"],
            tyre_stiffness_scale=v["tyre_stiffness_scale"],
            coulomb_friction_n=v["coulomb_friction_n"],
        )

    def columns(self) -> dict[str, Any]:
        """Flat table columns: per-corner parameters as ``<name>_<corner>``."""
        out: dict[str, Any] = {"car": self.car}
        for name, value in self.values.items():
            if isinstance(value, tuple):
                out.update({f"{name}_{c}": x for c, x in zip(CORNERS, value, strict=True)})
            else:
                out[name] = value
        out["road_seed"] = self.road_seed
        return out


def _draw(rng: np.random.Generator, d: dict[str, Any], size: int) -> list[Any]:
    kind = d["dist"]
    if kind == "fixed":
        return [d["value"]] * size
    if kind == "uniform":
        return [float(x) for x in rng.uniform(d["low"], d["high"], size)]
    if kind == "normal":
        x = rng.normal(d["mean"], d["std"], size)
        return [float(v) for v in np.clip(x, d.get("low", -np.inf), d.get("high", np.inf))]
    idx = rng.choice(len(d["values"]), size=size, p=d["weights"])
    return [d["values"][int(i)] for i in idx]


def draw_car(spec: StudySpec, car: int) -> CarDraw:
    """Car ``car``'s parameters: every parameter in :data:`PARAMETERS` order, then its road seed."""
    rng = np.random.default_rng((spec.seed, car))
    values: dict[str, Any] = {}
    for name, (per_corner, _) in PARAMETERS.items():
        drawn = _draw(rng, spec.distribution(name), 4 if per_corner else 1)
        values[name] = tuple(drawn) if per_corner else drawn[0]
    return CarDraw(car, values, int(rng.integers(0, 2**31 - 1)))
