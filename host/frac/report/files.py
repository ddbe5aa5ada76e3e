"""Result files of a run: time series (NPZ for every car and signal, CSV for one car) and metrics JSON."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from frac.corners import CORNERS
from frac.simulate import SimulationResult

TIME_SERIES_FORMATS = ("npz", "csv")


def write_time_series(result: SimulationResult, path: Path, fmt: str = "npz", car: int = 0) -> Path:
    """Write one run's signals. NPZ keeps every car and signal; CSV one car, a column per signal and corner."""
    if fmt == "npz":
        out = path.with_suffix(".npz")
        arrays: dict[str, np.ndarray] = {"t_s": result.t_s, **result.signals}
        np.savez_compressed(out, **arrays)  # type: ignore[arg-type]
        return out
    if fmt != "csv":
        raise ValueError(f"unknown time-series format {fmt!r}; choose from {', '.join(TIME_SERIES_FORMATS)}")
    out = path.with_suffix(".csv")
    series = result.car(car)
    header = ["t_s"]
    columns = [result.t_s]
    for name, arr in series.items():
        if arr.ndim == 1:
            header.append(name)
            columns.append(arr)
        else:
            for j, corner in enumerate(CORNERS):
                header.append(f"{name}_{corner}")
                columns.append(arr[:, j])
    with out.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in zip(*columns, strict=True):
            writer.writerow([f"{v:.9g}" for v in row])
    return out


def write_metrics_json(metrics: Mapping[str, Mapping[str, float]], path: Path, settings: Mapping[str, object]) -> Path:
    """``{"settings": ..., "controllers": {name: {metric: value}}}``; NaN written as null."""

    def clean(v: float) -> float | None:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    doc = {
        "settings": dict(settings),
        "controllers": {name: {k: clean(v) for k, v in m.items()} for name, m in metrics.items()},
    }
    path.write_text(json.dumps(doc, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    return path
