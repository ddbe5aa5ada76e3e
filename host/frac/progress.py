"""Progress of long runs on stderr: a tqdm bar on a terminal, a few plain lines when piped, nothing when quiet.

On a TTY the bar shows the fraction, elapsed time, ETA and (when the caller gives the run's simulated
duration) simulated seconds per wall second. Piped to a file there are no ``\\r`` updates: one line at
0 %, 25 %, 50 %, 75 % and 100 %. An interrupted run closes its bar (:func:`close_open_bars`) so the next
message starts on a clean line. :func:`compile_note` says when numba has nothing cached yet, because
the first run then spends its first minute compiling (``.ci/setup.sh`` compiles ahead of time with
``python -m frac.warmup``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

ProgressCallback = Callable[[float], None]
PLAIN_STEPS = (0.25, 0.5, 0.75, 1.0)
_OPEN: list[Any] = []  # tqdm bars not yet at 100 %


def _is_tty(stream: IO[str]) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def progress_bar(label: str, simulated_s: float | None = None, stream: IO[str] | None = None) -> ProgressCallback:
    """A callback taking the fraction done (0..1) that shows the run's progress on ``stream`` (stderr)."""
    out = stream if stream is not None else sys.stderr
    if _is_tty(out):
        return _tqdm_callback(label, simulated_s, out)
    return _plain_callback(label, simulated_s, out)


def _tqdm_callback(label: str, simulated_s: float | None, out: IO[str]) -> ProgressCallback:
    from tqdm import tqdm

    total = simulated_s if simulated_s else 1.0
    unit = "s sim" if simulated_s else ""
    columns = shutil.get_terminal_size((100, 24)).columns or 100  # a pty without a size says 0: tqdm draws nothing
    bar = tqdm(total=total, desc=f"  {label}", unit=unit, file=out, leave=True, ncols=min(columns, 110),
               mininterval=0.5,
               bar_format="{desc:<30} {percentage:5.1f}%|{bar:24}| {n:.3g}/{total:.3g}{unit} [{elapsed}<{remaining}"
                          "{postfix}]" if simulated_s else None)  # fmt: skip
    _OPEN.append(bar)

    def report(fraction: float) -> None:
        target = min(max(fraction, 0.0), 1.0) * total
        if target > bar.n:
            bar.update(target - bar.n)
        if fraction >= 1.0 and bar in _OPEN:
            bar.close()
            _OPEN.remove(bar)

    return report


def _plain_callback(label: str, simulated_s: float | None, out: IO[str]) -> ProgressCallback:
    import time

    start = time.perf_counter()
    next_step = [0]
    out.write(f"  {label}: started" + (f", {simulated_s:g} s to simulate\n" if simulated_s else "\n"))
    out.flush()

    def report(fraction: float) -> None:
        reached = None
        while next_step[0] < len(PLAIN_STEPS) and fraction >= PLAIN_STEPS[next_step[0]] - 1e-12:
            reached = PLAIN_STEPS[next_step[0]]
            next_step[0] += 1
        if reached is not None:
            out.write(f"  {label}: {reached * 100:.0f}% after {time.perf_counter() - start:.1f} s\n")
            out.flush()

    return report


def close_open_bars() -> None:
    """Close every unfinished bar (Ctrl-C): the cursor goes to a new line, the bar stays as it was."""
    while _OPEN:
        bar = _OPEN.pop()
        with contextlib.suppress(Exception):
            bar.close()


def numba_cache_is_empty() -> bool:
    """True when the plant's numba functions have no cached machine code yet (first run compiles)."""
    import frac.plant

    cache_root = os.environ.get("NUMBA_CACHE_DIR")
    src = Path(frac.plant.__file__).resolve()
    if cache_root:
        return not any(Path(cache_root).rglob("plant.*.nbi"))
    return not any((src.parent / "__pycache__").glob("plant.*.nbi"))


def compile_note(stream: IO[str] | None = None) -> None:
    """Say, once, that this first run compiles the simulation with numba before any progress shows."""
    if _NOTED or not numba_cache_is_empty():
        return
    _set_noted()
    out = stream if stream is not None else sys.stderr
    out.write("frac: note: first run: numba compiles the simulation (about a minute on 2 cores); later runs use "
              "its cache (python -m frac.warmup does this ahead of time)\n")  # fmt: skip
    out.flush()


_NOTED = False


def _set_noted() -> None:
    global _NOTED
    _NOTED = True
