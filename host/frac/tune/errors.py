"""The one error type of ``frac tune``."""

from __future__ import annotations


class TuneError(ValueError):
    """A tuning request that cannot be carried out (bad option, bad base calibration); one line."""
