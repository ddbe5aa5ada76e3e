"""pytest set-up of the vcan HIL tests (tests/hil/test_hil_*.py).

They need a real SocketCAN ``vcan0`` (CAN FD). tests/hil/run-vcan.sh provides one (on this machine
or in a throwaway VM) and sets ``FRAC_VCAN_PATH``; without it every test here is skipped, or fails
with ``FRAC_REQUIRE_VCAN=1``. At the end of the session a marker file
``$FRAC_VCAN_RESULTS/hil-vcan-session.json`` records what ran (passed/failed/skipped counts, the
vcan path, figures the tests measured); tests/hil/run-hil-tests.sh refuses a run without it.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "python"))  # the shared bus cases (test_hil_cases.py)

MARKER_NAME = "hil-vcan-session.json"
_OUTCOMES: dict[str, str] = {}
_FIGURES: dict[str, Any] = {}
_START = time.time()


def vcan_available() -> bool:
    return bool(os.environ.get("FRAC_VCAN_PATH")) and Path("/sys/class/net", channel()).exists()


def channel() -> str:
    return os.environ.get("FRAC_VCAN_CHANNEL", "vcan0")


def results_dir() -> Path:
    d = Path(os.environ.get("FRAC_VCAN_RESULTS", REPO / "build" / "hil-vcan"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "vcan: needs a real SocketCAN vcan0 (run through tests/hil/run-vcan.sh)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if vcan_available():
        return
    if os.environ.get("FRAC_REQUIRE_VCAN") == "1":
        return  # the fixture below fails each test instead
    skip = pytest.mark.skip(reason="no vcan0: run through tests/hil/run-vcan.sh (FRAC_VCAN_PATH unset)")
    for item in items:
        item.add_marker(skip)


@pytest.fixture(autouse=True)
def _require_vcan() -> None:
    if not vcan_available():
        pytest.fail("FRAC_REQUIRE_VCAN=1 but no vcan0 (run through tests/hil/run-vcan.sh)")


@pytest.fixture(scope="session")
def calibration() -> Any:
    from frac.calibration import load_calibration

    return load_calibration()


@pytest.fixture(scope="session")
def figures() -> dict[str, Any]:
    """Measured numbers a test wants in the session marker (and the report)."""
    return _FIGURES


@pytest.fixture(scope="session")
def results() -> Path:
    return results_dir()


def _progress(line: str) -> None:
    """One line per step for the progress watchdog of tests/hil/run-vcan.sh ($FRAC_VCAN_PROGRESS)."""
    path = os.environ.get("FRAC_VCAN_PROGRESS")
    if path:
        with open(path, "a", encoding="utf-8") as f:
            f.write(f"{time.time() - _START:7.1f}s {line}\n")


def pytest_collection_finish(session: pytest.Session) -> None:
    _progress(f"collected {len(session.items)} tests")


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """One outcome per test: the call's, or a failure/skip of set-up or tear-down."""
    if report.when == "teardown":
        _progress(f"{len(_OUTCOMES)} done: {report.nodeid} {_OUTCOMES.get(report.nodeid, report.outcome)}")
    if (report.when == "call" or report.outcome != "passed") and (
        report.nodeid not in _OUTCOMES or report.outcome != "passed"
    ):
        _OUTCOMES[report.nodeid] = report.outcome


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    counts = {k: sum(1 for v in _OUTCOMES.values() if v == k) for k in ("passed", "failed", "skipped")}
    doc = {
        "vcan_path": os.environ.get("FRAC_VCAN_PATH"),
        "channel": channel(),
        "vcan_present": Path("/sys/class/net", channel()).exists(),
        "kernel": platform.release(),
        "collected": session.testscollected,
        **counts,
        "exit_status": int(exitstatus),
        "duration_s": round(time.time() - _START, 1),
        "tests": _OUTCOMES,
        "figures": _FIGURES,
    }
    path = results_dir() / MARKER_NAME
    path.write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
