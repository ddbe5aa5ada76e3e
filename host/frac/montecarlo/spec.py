"""The study file of ``frac montecarlo``: how many cars, which controllers, and each parameter's distribution.

Example (every key optional; the defaults are the ones shown in :data:`EXAMPLE`)::

    cars = 256                 # cars per controller
    duration_s = 10.0          # simulated time per car
    seed = 1                   # master seed: car i draws from the stream (seed, i)
    chunk_cars = 32            # cars per Dask task (one compiled batch)
    controllers = ["passive", "frac"]

    [distributions]            # each: {dist = "fixed" | "uniform" | "normal" | "choice", ...}
    sprung_mass_scale = {dist = "uniform", low = 0.9, high = 1.2}
    spring_scale = {dist = "normal", mean = 1.0, std = 0.05, low = 0.8, high = 1.2}   # per corner
    road_class = {dist = "choice", values = ["C", "D"], weights = [0.7, 0.3]}

Parameters (:data:`PARAMETERS`): factors on the calibration's sprung mass, pitch and roll inertia,
tyre stiffness (one per car), spring and damper (one draw per corner), dry friction per damper (N,
per corner), vehicle speed (m/s) and ISO 8608 road class. The road seed of car i is drawn from its
stream too. ``normal`` with ``low``/``high`` is clipped to that range.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from frac.controllers import ControllerError, resolve_controller_name
from frac.montecarlo.errors import MonteCarloError
from frac.road import ISO8608_CLASS_GD_N0_M3

#: parameter -> (per corner?, default distribution). Order fixes the draw order of every car's stream.
PARAMETERS: dict[str, tuple[bool, dict[str, Any]]] = {
    "sprung_mass_scale": (False, {"dist": "fixed", "value": 1.0}),
    "pitch_inertia_scale": (False, {"dist": "fixed", "value": 1.0}),
    "roll_inertia_scale": (False, {"dist": "fixed", "value": 1.0}),
    "spring_scale": (True, {"dist": "fixed", "value": 1.0}),
    "damper_scale": (True, {"dist": "fixed", "value": 1.0}),
    "tyre_stiffness_scale": (False, {"dist": "fixed", "value": 1.0}),
    "coulomb_friction_n": (True, {"dist": "fixed", "value": 0.0}),
    "speed_m_per_s": (False, {"dist": "fixed", "value": 20.0}),
    "road_class": (False, {"dist": "fixed", "value": "C"}),
}
#: smallest value each numeric parameter may take (scales and speed > 0, friction >= 0)
_LOWER = {"coulomb_friction_n": 0.0}
_KEYS = {"fixed": {"value"}, "uniform": {"low", "high"}, "normal": {"mean", "std"}, "choice": {"values"}}
_OPTIONAL = {"normal": {"low", "high"}, "choice": {"weights"}}

EXAMPLE = """\
cars = 256
duration_s = 10.0
seed = 1
chunk_cars = 32
controllers = ["passive", "frac"]

[distributions]
sprung_mass_scale = {dist = "uniform", low = 0.9, high = 1.2}
pitch_inertia_scale = {dist = "uniform", low = 0.9, high = 1.2}
roll_inertia_scale = {dist = "uniform", low = 0.9, high = 1.2}
spring_scale = {dist = "normal", mean = 1.0, std = 0.05, low = 0.8, high = 1.2}
damper_scale = {dist = "normal", mean = 1.0, std = 0.1, low = 0.5, high = 1.3}
tyre_stiffness_scale = {dist = "uniform", low = 0.9, high = 1.1}
coulomb_friction_n = {dist = "uniform", low = 0.0, high = 100.0}
speed_m_per_s = {dist = "uniform", low = 10.0, high = 30.0}
road_class = {dist = "choice", values = ["B", "C", "D"], weights = [0.3, 0.5, 0.2]}
"""


@dataclass(frozen=True)
class StudySpec:
    """A checked study: see the module docstring."""

    cars: int = 256
    duration_s: float = 10.0
    seed: int = 1
    chunk_cars: int = 32
    controllers: tuple[str, ...] = ("passive", "frac")
    distributions: dict[str, dict[str, Any]] = field(default_factory=dict)
    source: str = "(defaults)"

    def distribution(self, name: str) -> dict[str, Any]:
        return self.distributions.get(name, PARAMETERS[name][1])


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MonteCarloError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _check_distribution(name: str, d: Any) -> dict[str, Any]:
    where = f"distributions.{name}"
    if not isinstance(d, dict) or d.get("dist") not in _KEYS:
        raise MonteCarloError(f"{where} must be a table with dist = {' | '.join(map(repr, _KEYS))}")
    kind = d["dist"]
    keys = set(d) - {"dist"}
    missing = _KEYS[kind] - keys
    extra = keys - _KEYS[kind] - _OPTIONAL.get(kind, set())
    if missing or extra:
        raise MonteCarloError(f"{where} ({kind}) needs {', '.join(sorted(_KEYS[kind]))}"
                              + (f"; unknown key {sorted(extra)[0]!r}" if extra else ""))  # fmt: skip
    is_class = name == "road_class"
    if kind == "choice":
        values = d["values"]
        if not isinstance(values, list) or not values:
            raise MonteCarloError(f"{where}.values must be a non-empty list")
        vals = [_check_value(name, v, where) for v in values]
        weights = d.get("weights", [1.0] * len(vals))
        if not isinstance(weights, list) or len(weights) != len(vals):
            raise MonteCarloError(f"{where}.weights must be a list as long as values")
        w = [_number(f"{where}.weights", x) for x in weights]
        if any(x < 0 for x in w) or sum(w) <= 0:
            raise MonteCarloError(f"{where}.weights must be >= 0 with a positive sum")
        return {"dist": kind, "values": vals, "weights": [x / sum(w) for x in w]}
    if kind == "fixed":
        return {"dist": kind, "value": _check_value(name, d["value"], where)}
    if is_class:
        raise MonteCarloError(f"{where}: road_class takes dist = 'fixed' or 'choice'")
    out: dict[str, Any] = {"dist": kind, **{k: _number(f"{where}.{k}", d[k]) for k in keys}}
    low = out.get("low", out.get("mean", 0.0) - 10.0 * out.get("std", 0.0))
    if kind == "uniform" and not out["low"] < out["high"]:
        raise MonteCarloError(f"{where}: low must be < high")
    if kind == "normal" and not out["std"] >= 0.0:
        raise MonteCarloError(f"{where}.std must be >= 0")
    if kind == "normal" and "low" in out and "high" in out and not out["low"] < out["high"]:
        raise MonteCarloError(f"{where}: low must be < high")
    lower = _LOWER.get(name)
    if (lower is None and low <= 0.0) or (lower is not None and low < lower):
        bound = "> 0" if lower is None else f">= {lower:g}"
        raise MonteCarloError(f"{where} can give values outside {name} {bound}: set low (normal: clip with low)")
    return out


def _check_value(name: str, value: Any, where: str) -> Any:
    if name == "road_class":
        if value not in ISO8608_CLASS_GD_N0_M3:
            raise MonteCarloError(f"{where}: {value!r} is not an ISO 8608 class (A..H)")
        return value
    v = _number(where, value)
    lower = _LOWER.get(name)
    if (lower is None and v <= 0.0) or (lower is not None and v < lower):
        raise MonteCarloError(f"{where}: {name} must be {'> 0' if lower is None else f'>= {lower:g}'}, got {v:g}")
    return v


def _int(where: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise MonteCarloError(f"{where} must be an integer >= {low}, got {value!r}")
    return value


def _controllers(names: list[str]) -> tuple[str, ...]:
    try:
        return tuple(dict.fromkeys(resolve_controller_name(c) for c in names))
    except ControllerError as exc:
        raise MonteCarloError(str(exc)) from None


def parse_spec(doc: dict[str, Any], source: str = "(inline)") -> StudySpec:
    """A :class:`StudySpec` from a parsed TOML document; every problem is one :class:`MonteCarloError` line."""
    known = {"cars", "duration_s", "seed", "chunk_cars", "controllers", "distributions"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise MonteCarloError(f"{source}: unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")
    base = StudySpec()
    duration = _number("duration_s", doc.get("duration_s", base.duration_s))
    if duration <= 0.0:
        raise MonteCarloError(f"duration_s must be > 0, got {duration:g}")
    controllers = doc.get("controllers", list(base.controllers))
    if not isinstance(controllers, list) or not controllers or not all(isinstance(c, str) for c in controllers):
        raise MonteCarloError("controllers must be a non-empty list of names")
    dists = doc.get("distributions", {})
    if not isinstance(dists, dict):
        raise MonteCarloError("[distributions] must be a table")
    bad = sorted(set(dists) - set(PARAMETERS))
    if bad:
        raise MonteCarloError(f"unknown parameter {bad[0]!r} in [distributions] (known: {', '.join(PARAMETERS)})")
    return StudySpec(
        cars=_int("cars", doc.get("cars", base.cars), 1),
        duration_s=duration,
        seed=_int("seed", doc.get("seed", base.seed), 0),
        chunk_cars=_int("chunk_cars", doc.get("chunk_cars", base.chunk_cars), 1),
        controllers=_controllers(controllers),
        distributions={name: _check_distribution(name, d) for name, d in dists.items()},
        source=source,
    )


def load_spec(path: Path | None) -> StudySpec:
    """The study in TOML file ``path`` (``None``: :data:`EXAMPLE`)."""
    if path is None:
        return parse_spec(tomllib.loads(EXAMPLE), "(built-in example)")
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise MonteCarloError(f"cannot read study file {path}: {exc.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MonteCarloError(f"{path}: not valid TOML ({exc})") from None
    return parse_spec(doc, str(path))
