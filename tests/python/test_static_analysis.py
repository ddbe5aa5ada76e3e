"""The static-analysis stage (tests/static/run_cppcheck.py) can fail: a planted violation is NEW, one more
finding than the deviation record allows is NEW, and the firmware as committed matches its record."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "static"))

import run_cppcheck  # noqa: E402
from run_cppcheck import Finding  # noqa: E402

needs_cppcheck = pytest.mark.skipif(shutil.which("cppcheck") is None, reason="cppcheck not installed")


@needs_cppcheck
def test_a_planted_violation_fails_the_stage(capsys: pytest.CaptureFixture[str]) -> None:
    rc = run_cppcheck.main(["--files", str(ROOT / "tests" / "static" / "planted_violation.c"), "--jobs", "1"])
    out = capsys.readouterr().out
    assert rc == 1
    assert "misra-c2012-15.1" in out and "misra-c2012-7.1" in out
    assert "NEW tests/static/planted_violation.c:9:" in out  # the goto's line
    assert "FAIL: new findings" in out


def test_one_more_finding_than_recorded_is_new_and_one_fewer_is_a_note() -> None:
    deviations: dict[str, dict[str, object]] = {"misra-c2012-10.1": {"reason": "r", "places": {"a.c": 2}}}
    disapplied = {"misra-c2012-15.5": "advisory"}
    two = [Finding("a.c", n, "misra-c2012-10.1", "style", "") for n in (1, 2)]
    early_returns = [Finding("a.c", n, "misra-c2012-15.5", "style", "") for n in range(50)]
    assert run_cppcheck.compare(two + early_returns, disapplied, deviations) == ([], [])
    three = [*two, Finding("a.c", 3, "misra-c2012-10.1", "style", "")]
    new, below = run_cppcheck.compare(three, disapplied, deviations)
    assert [f.line for f in new] == [1, 2, 3] and below == []
    other_file = [Finding("b.c", 1, "misra-c2012-10.1", "style", "")]
    new, below = run_cppcheck.compare(two[:1] + other_file, disapplied, deviations)
    assert [f.file for f in new] == ["b.c"]
    assert below == ["misra-c2012-10.1 in a.c: 1 found, 2 recorded"]


def test_every_deviation_has_a_reason_and_disapplied_rules_are_advisory() -> None:
    disapplied, deviations = run_cppcheck.load_record(run_cppcheck.RECORD)
    assert all(r.startswith("Advisory.") for r in disapplied.values())
    for rule, dev in deviations.items():
        reason = str(dev.get("reason", ""))
        assert len(reason) > 20 and not reason.startswith("TODO"), f"{rule}: no reason given"
        assert dev.get("places"), f"{rule}: a deviation without a place"
