"""Shared pytest fixtures for the frac host package."""

import pytest

from frac.calibration import Calibration, load_calibration


@pytest.fixture(scope="session")
def calibration() -> Calibration:
    """The packaged default calibration (host/frac/calibration/default.toml)."""
    return load_calibration()
