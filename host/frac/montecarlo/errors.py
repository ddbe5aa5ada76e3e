"""The one error type of :mod:`frac.montecarlo`: a study that cannot be run as written; one-line message."""

from __future__ import annotations


class MonteCarloError(ValueError):
    """Bad study file, distribution, option or scheduler address."""
