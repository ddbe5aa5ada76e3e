"""The mutation check of the ECU safety rules (tests/mutation/): every mutation applies, and a sample is killed.

tests/mutation/mutants.py holds one or more mutations of the C application per safety rule of
tests/python/test_ecu_safety.py; tests/mutation/run_mutants.py builds each and runs the rule's tests
against it (all of them: ~3 s per mutant, a benchmark-like run for the report). Here, for the CI stage:

* every mutation's text occurs exactly once in its file (a mutant that no longer applies is a defect);
* every rule of test_ecu_safety.py has a mutant, and every mutant's rule is tested;
* the CI sample (mutants.CI_SAMPLE: a flipped comparison, an accepted forgery, a deleted ramp) is built and killed.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "mutation"))

import mutants  # noqa: E402
import run_mutants  # noqa: E402


def _rules_in_safety_tests() -> set[str]:
    tree = ast.parse((ROOT / "tests" / "python" / "test_ecu_safety.py").read_text(encoding="utf-8"))
    return {
        str(deco.args[0].value)
        for node in ast.walk(tree) if isinstance(node, ast.FunctionDef)
        for deco in node.decorator_list
        if isinstance(deco, ast.Call) and getattr(deco.func, "id", "") == "rule"
        and isinstance(deco.args[0], ast.Constant)
    }  # fmt: skip


@pytest.mark.parametrize("mutant", mutants.MUTANTS, ids=lambda m: m.name)
def test_every_mutation_applies_exactly_once(mutant: mutants.Mutant) -> None:
    text = (ROOT / mutant.file).read_text(encoding="utf-8")
    assert text.count(mutant.old) == 1, f"{mutant.name}: the code changed; update tests/mutation/mutants.py"
    assert mutant.old != mutant.new


def test_every_rule_has_a_mutant_and_every_mutant_a_rule() -> None:
    rules = _rules_in_safety_tests()
    mutated = {m.rule for m in mutants.MUTANTS}
    assert rules - mutated == set(), "rules without a mutation that must break them"
    assert mutated - rules <= {"degrade_reason"}, "mutants of rules no test names"
    assert len({m.name for m in mutants.MUTANTS}) == len(mutants.MUTANTS)


@pytest.mark.slow
@pytest.mark.parametrize("name", mutants.CI_SAMPLE)
def test_sampled_mutants_are_killed(name: str) -> None:
    mutant = next(m for m in mutants.MUTANTS if m.name == name)
    verdict, why = run_mutants.verdict(mutant, run_mutants.compile_objects())
    assert verdict == "KILLED", f"{name}: {verdict} ({why})"
