"""On-target tests: QEMU Cortex-M images vs their host twins, and the firmware checks.

Not in the default pytest testpaths (tests/python); run explicitly:
    .venv/bin/python -m pytest tests/target
Skipped when the cross toolchain, QEMU or cmake is missing.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
BUILD = ROOT / "build"

pytestmark = pytest.mark.skipif(
    not all(shutil.which(t) for t in ("arm-none-eabi-gcc", "qemu-system-arm", "cmake", "gcc")),
    reason="needs arm-none-eabi-gcc, qemu-system-arm, cmake and gcc",
)


def _run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def built() -> str:
    """Build host twin + cm4 + cm0 and compare every image (one pass, reused below)."""
    res = _run(["bash", str(HERE / "compare-host-target.sh"), "-B", str(BUILD)])
    return res.stdout + res.stderr + f"\nexit status {res.returncode}\n"


def test_host_and_target_outputs_identical(built: str) -> None:
    assert "exit status 0" in built, built
    assert " 0 failed" in built, built


@pytest.mark.parametrize("target", ["cm4", "cm0"])
def test_ctest_on_target(built: str, target: str) -> None:
    # qemu runs, harness self-tests, no-float/libm check, size and stack budgets
    res = _run(["ctest", "--test-dir", str(BUILD / f"target-{target}"), "--output-on-failure"])
    assert res.returncode == 0, res.stdout + res.stderr
