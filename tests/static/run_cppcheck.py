#!/usr/bin/env python3
"""cppcheck (its own checks + the MISRA C:2012 addon) over the firmware, against the deviation record.

    .venv/bin/python tests/static/run_cppcheck.py                 the CI stage `static`
    .venv/bin/python tests/static/run_cppcheck.py --update        rewrite the counts of the record (review the diff!)
    .venv/bin/python tests/static/run_cppcheck.py --files F.c ... check other files (the planted-violation test)

What is analysed: every .c of firmware/src and firmware/generated, with firmware/include and
firmware/generated on the include path, so the headers are analysed where they are included.

The deviation record is tests/static/misra-deviations.toml (its reasons are explained in docs/misra.md):

* ``[disapplied."<id>"]`` - an ADVISORY rule the project does not apply (MISRA Compliance:2020 allows
  disapplying advisory guidelines in the re-categorisation plan). Findings of it are counted and
  printed, never a failure.
* ``[deviation."<id>"]`` - a rule (required, or one of cppcheck's own checks) with a reason and, per
  file, the number of findings accepted there. More findings of that rule in a file than recorded, or a
  finding of a rule/file pair the record does not list, FAILS the stage: a new violation needs a code
  fix or a reviewed deviation (``--update`` rewrites the counts, the reason stays).

Line numbers are deliberately not part of the record: other changes to a file move them, the count
per file and rule does not move unless a finding appears or goes away.

Output: one line per new finding (file:line: id message), a summary line, and build/static/cppcheck.json
(all findings, the per-rule counts, the verdict). Exit 0 clean, 1 new findings, 2 usage or tool error.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tomllib
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RECORD = ROOT / "tests" / "static" / "misra-deviations.toml"
OUT = ROOT / "build" / "static"
INCLUDES = ("firmware/include", "firmware/generated")
SOURCE_DIRS = ("firmware/src", "firmware/generated")
TEMPLATE = "{file}\t{line}\t{id}\t{severity}\t{message}"
ENABLE = "warning,style,performance,portability"


@dataclass(frozen=True)
class Finding:
    file: str  # repository-relative
    line: int
    rule: str
    severity: str
    message: str


def default_sources() -> list[Path]:
    return sorted(p for d in SOURCE_DIRS for p in (ROOT / d).glob("*.c"))


def run_cppcheck(sources: list[Path], jobs: int) -> list[Finding]:
    exe = shutil.which("cppcheck")
    if exe is None:
        raise SystemExit("run_cppcheck: cppcheck not found (bash .ci/setup.sh installs it)")
    cache = OUT / "cppcheck-cache"
    cache.mkdir(parents=True, exist_ok=True)
    cmd = [exe, "--addon=misra", "--std=c99", f"--enable={ENABLE}", "--inline-suppr", "-q", f"-j{jobs}",
           "--suppress=missingIncludeSystem", "--suppress=unmatchedSuppression", "--error-exitcode=0",
           f"--cppcheck-build-dir={cache}", f"--template={TEMPLATE}",
           *(f"-I{ROOT / i}" for i in INCLUDES), *map(str, sources)]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if res.returncode != 0:
        raise SystemExit(f"run_cppcheck: cppcheck exit {res.returncode}: {res.stderr.strip()[-400:]}")
    findings = []
    for line in res.stderr.splitlines():
        parts = line.split("\t", 4)
        if len(parts) != 5 or not parts[1].isdigit():
            continue
        path = Path(parts[0])
        rel = path.resolve().relative_to(ROOT).as_posix() if path.resolve().is_relative_to(ROOT) else parts[0]
        findings.append(Finding(rel, int(parts[1]), parts[2], parts[3], parts[4]))
    return findings


def load_record(path: Path) -> tuple[dict[str, str], dict[str, dict[str, object]]]:
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    disapplied = {rule: str(v["reason"]) for rule, v in doc.get("disapplied", {}).items()}
    deviations = dict(doc.get("deviation", {}))
    return disapplied, deviations


def compare(findings: list[Finding], disapplied: dict[str, str],
            deviations: dict[str, dict[str, object]]) -> tuple[list[Finding], list[str]]:  # fmt: skip
    """The findings beyond the record (all of a file/rule pair's, for the report) and the pairs now below it."""
    counts = Counter((f.file, f.rule) for f in findings if f.rule not in disapplied)
    new: list[Finding] = []
    for (file, rule), n in sorted(counts.items()):
        places = deviations.get(rule, {}).get("places", {})
        allowed = int(places.get(file, 0)) if isinstance(places, dict) else 0
        if n > allowed:
            new += [f for f in findings if (f.file, f.rule) == (file, rule)]
    below = []
    for rule, dev in deviations.items():
        places = dev.get("places", {})
        for file, allowed in (places.items() if isinstance(places, dict) else []):
            if counts.get((file, rule), 0) < int(allowed):
                below.append(f"{rule} in {file}: {counts.get((file, rule), 0)} found, {allowed} recorded")
    return new, below


def write_record(path: Path, findings: list[Finding], disapplied: dict[str, str],
                 deviations: dict[str, dict[str, object]]) -> None:  # fmt: skip
    """The same record with the counts of today's findings (reasons kept; a new rule gets a TODO reason)."""
    counts = Counter((f.rule, f.file) for f in findings if f.rule not in disapplied)
    rules = sorted({r for r, _ in counts}, key=_rule_key)
    head = path.read_text(encoding="utf-8").split("\n[", 1)[0].rstrip() + "\n" if path.exists() else ""
    out = [head]
    for rule in sorted(disapplied, key=_rule_key):
        out.append(f'\n[disapplied."{rule}"]\nreason = {json.dumps(disapplied[rule])}\n')
    for rule in rules:
        reason = str(deviations.get(rule, {}).get("reason", "TODO: why this finding is accepted"))
        out.append(f'\n[deviation."{rule}"]\nreason = {json.dumps(reason)}\n')
        out.append(f'[deviation."{rule}".places]\n')
        out += [f'"{file}" = {n}\n' for (r, file), n in sorted(counts.items()) if r == rule]
    path.write_text("".join(out), encoding="utf-8")


def _rule_key(rule: str) -> tuple[str, ...]:
    tail = rule.removeprefix("misra-c2012-")
    return ("0", *(p.zfill(3) for p in tail.split("."))) if tail != rule else ("1", rule)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--files", nargs="+", type=Path, help="C files to check instead of the firmware")
    ap.add_argument("--record", type=Path, default=RECORD, help="deviation record (default: %(default)s)")
    ap.add_argument("--update", action="store_true", help="rewrite the record's counts to today's findings")
    ap.add_argument("--jobs", type=int, default=2, help="cppcheck -j (default: %(default)s)")
    args = ap.parse_args(argv)
    try:
        disapplied, deviations = load_record(args.record)
    except (OSError, tomllib.TOMLDecodeError, KeyError) as exc:
        print(f"run_cppcheck: cannot read the deviation record {args.record}: {exc}", file=sys.stderr)
        return 2
    sources = [p.resolve() for p in args.files] if args.files else default_sources()
    missing = [str(p) for p in sources if not p.is_file()]
    if missing:
        print(f"run_cppcheck: no such file: {', '.join(missing)}", file=sys.stderr)
        return 2
    findings = run_cppcheck(sources, args.jobs)
    if args.update:
        write_record(args.record, findings, disapplied, deviations)
        print(f"run_cppcheck: wrote {args.record} ({len(findings)} findings); review the diff, give reasons")
        return 0
    new, below = compare(findings, disapplied, deviations)
    by_rule = Counter(f.rule for f in findings)
    OUT.mkdir(parents=True, exist_ok=True)
    report = {"files": [str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p) for p in sources],
              "findings": [f.__dict__ for f in findings], "per_rule": dict(sorted(by_rule.items())),
              "disapplied": sum(n for r, n in by_rule.items() if r in disapplied),
              "deviated": sum(n for r, n in by_rule.items() if r not in disapplied) - len(new),
              "new": [f.__dict__ for f in new], "below_record": below}  # fmt: skip
    (OUT / "cppcheck.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    for f in new:
        print(f"NEW {f.file}:{f.line}: {f.rule} ({f.severity}) {f.message}")
    for b in below:
        print(f"note: fewer findings than recorded ({b}): run with --update to tighten the record")
    print(f"cppcheck + MISRA C:2012 over {len(sources)} files: {len(findings)} findings, "
          f"{report['disapplied']} of disapplied advisory rules, {report['deviated']} recorded deviations, "
          f"{len(new)} new")  # fmt: skip
    if new:
        print("FAIL: new findings; fix them, or add a deviation with its reason to "
              f"{args.record.relative_to(ROOT) if args.record.is_relative_to(ROOT) else args.record} (docs/misra.md)")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
