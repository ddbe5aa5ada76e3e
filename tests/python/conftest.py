"""Shared pytest fixtures for the frac host package, and the ``--slow`` switch.

Tests marked ``slow`` (long fuzzing and corpus versions of a default test) are skipped unless
``--slow`` is given: ``pytest --slow -m slow tests/python`` runs only them.
"""

import pytest

from frac.calibration import Calibration, load_calibration


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--slow", action="store_true", default=False, help="also run the tests marked slow")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def calibration() -> Calibration:
    """The packaged default calibration (host/frac/calibration/default.toml)."""
    return load_calibration()
