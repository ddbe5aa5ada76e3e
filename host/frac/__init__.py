"""FRAC: host side of the fuzzy robust-adaptive active-suspension controller.

Modules are named for what they hold: ``calibration`` (the one parameter file),
``plant`` (the 7-DOF full car), ``road`` (road profiles), ``fam`` (exact Mamdani
inference), ``controllers`` (float reference controllers), ``metrics`` (ride and
handling figures), ``simulate`` (closed-loop runs) and ``cli`` (the ``frac`` command).

For notebooks and scripts the package itself is a small facade (:mod:`frac.api`, imported on first
use so ``import frac`` stays quick)::

    import frac
    run = frac.run("frac", "bump", duration_s=1.0)      # a SimulationResult with DataFrame/Figure views
    run.to_dataframe(); run.figure(); frac.metrics_dataframe([run])
"""

__version__ = "0.1.0"


import warnings
from collections.abc import Mapping


class FracDeprecationWarning(DeprecationWarning):
    """A name FRAC still accepts for one release; the ``frac`` command prints it as one ``frac: note:`` line."""


def current_name(name: str, renamed: Mapping[str, str], what: str) -> str:
    """``name``, or the name it was renamed to (old -> new in ``renamed``) with a FracDeprecationWarning."""
    new = renamed.get(name)
    if new is None:
        return name
    warnings.warn(f"{what} {name!r} is now called {new!r}", FracDeprecationWarning, stacklevel=3)
    return new


#: the notebook facade (frac.api), loaded on first attribute access
_API_NAMES = frozenset(
    {"Run", "body_figure", "frequency_response", "frf_dataframe", "frf_figure", "load_calibration", "make_road",
     "metrics_dataframe", "read_time_series", "run"}
)  # fmt: skip


def __getattr__(name: str) -> object:
    if name in _API_NAMES:
        from frac import api

        return getattr(api, name)
    raise AttributeError(f"module 'frac' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API_NAMES})
