"""``python -m frac.warmup``: compile FRAC's numba code ahead of time, so the first real run starts at once.

numba compiles the plant, the fuzzy sets and the float controllers on first use (about a minute on
2 cores) and caches the machine code beside the sources. This runs a 10 ms simulation of every
numba-compiled controller once; ``.ci/setup.sh`` calls it after installing. Safe to run again: with a
warm cache it takes a few seconds.
"""

from __future__ import annotations

import sys
import time

from frac.calibration import load_calibration
from frac.road import make_road
from frac.simulate import simulate

#: the controllers whose code numba compiles (the others reuse the plant's)
WARM_CONTROLLERS = ("passive", "flc", "pid", "frac", "frac-dense")


def main() -> int:
    from frac.progress import numba_cache_is_empty

    cal = load_calibration()
    road = make_road("ramp", cal.vehicle)
    cold = numba_cache_is_empty()
    t0 = time.perf_counter()
    for name in WARM_CONTROLLERS:
        simulate(cal, name, road, 0.01)
    what = "compiled" if cold else "checked the cache of"
    print(f"frac.warmup: {what} the numba code of {', '.join(WARM_CONTROLLERS)} in {time.perf_counter() - t0:.1f} s",
          file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
