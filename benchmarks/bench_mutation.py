#!/usr/bin/env python3
"""The whole mutation test of the C safety logic (CI runs a sample): every group of tests/mutation/targets.toml.

    .venv/bin/python benchmarks/bench_mutation.py [--group NAME ...] [--jobs N]

Runs tests/mutation/auto_mutate.py over all generated mutants (several seconds each: an incremental build
and the guarding tests), writes build/mutation/full.json and prints the score per group (new / known open /
equivalent survivors, tests/mutation/survivors.toml), every survivor that is not equivalent, and the run
time. Exit status: auto_mutate's.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "mutation"))

import auto_mutate  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--group", action="append", default=[], help="only this group (repeatable)")
    ap.add_argument("--jobs", type=int, default=2, help="build and ctest parallelism (default: %(default)s)")
    args = ap.parse_args()
    report = ROOT / "build" / "mutation" / "full.json"
    argv = ["--report", str(report), "--jobs", str(args.jobs)] + [a for g in args.group for a in ("--group", g)]
    rc = auto_mutate.main(argv)
    doc = json.loads(report.read_text(encoding="utf-8"))
    per: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for m in doc["mutants"]:
        per[m["group"]][m["verdict"]] += 1
    print(f"\n{'group':<20} {'killed':>7} {'new':>5} {'open':>5} {'equiv':>6} {'broken':>7} {'score':>7}")
    for g, n in sorted(per.items()):
        scored = n["KILLED"] + n["SURVIVED"] + n["OPEN"] + n["EXPLAINED"]
        score = 100 * n["KILLED"] / scored if scored else 100.0
        row = f"{n['KILLED']:>7} {n['SURVIVED']:>5} {n['OPEN']:>5} {n['EXPLAINED']:>6} {n['BROKEN']:>7}"
        print(f"{g:<20} {row} {score:>6.1f}%")
    for m in doc["mutants"]:
        if m["verdict"] in ("SURVIVED", "OPEN"):
            print(f"{m['verdict']} {m['id']} {m['file']}:{m['line']} {m['old']!r} -> {m['new']!r}")
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
