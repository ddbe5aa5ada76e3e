"""Result files of a run: time series (NPZ for every car and signal, CSV for one car) and metrics JSON."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from frac.corners import CORNERS
from frac.results_dir import atomic_output, json_clean, write_json_atomic
from frac.simulate import SimulationResult

TIME_SERIES_FORMATS = ("npz", "csv")


def write_time_series(result: SimulationResult, path: Path, fmt: str = "npz", car: int = 0) -> Path:
    """Write one run's signals (atomically). NPZ keeps every car and signal; CSV one car, a column per signal
    and corner. Arrays streamed to disk during the run (:mod:`frac.resources`) are copied in blocks."""
    if fmt == "npz":
        out = path.with_suffix(".npz")
        arrays: dict[str, np.ndarray] = {"t_s": result.t_s, **result.signals}
        with atomic_output(out) as tmp:
            np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]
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
    with atomic_output(out) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in zip(*columns, strict=True):
            writer.writerow([f"{v:.9g}" for v in row])
    return out


def write_metrics_json(
    metrics: Mapping[str, Mapping[str, float]],
    path: Path,
    settings: Mapping[str, object],
    *,
    complete: bool = True,
) -> Path:
    """``{"complete": ..., "settings": ..., "controllers": {name: {metric: value}}}``, atomically; NaN as null.

    ``complete`` is False while a run rewrites the file after each controller (and stays False if
    it stops early): the file then holds the controllers finished so far.
    """
    doc = {
        "complete": complete,
        "settings": dict(settings),
        "controllers": {name: dict(m) for name, m in metrics.items()},
    }
    return write_json_atomic(path, json_clean(doc))
