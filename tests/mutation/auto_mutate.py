#!/usr/bin/env python3
"""Generated mutation testing of the firmware: mutate C functions, rebuild, run the tests that must notice.

    .venv/bin/python tests/mutation/auto_mutate.py                       every group of targets.toml (long)
    .venv/bin/python tests/mutation/auto_mutate.py --group e2e           one group
    .venv/bin/python tests/mutation/auto_mutate.py --sample 8 --seed 1   the CI sample: 8 mutants, all groups
    .venv/bin/python tests/mutation/auto_mutate.py --list                the mutants, no build
    .venv/bin/python tests/mutation/auto_mutate.py --file firmware/src/frac_e2e.c \\
        --function frac_e2e_check --ctest test_app                       ad hoc: any file, functions, tests

Where tests/mutation/mutants.py (issue 10) lists hand-written mutants of the ECU rules, this script GENERATES
mutants of any file list, so that a new check gets mutated without anyone writing its mutant. Operators,
applied to the code (never to comments, strings or preprocessor lines) inside the chosen functions:

  ror     a comparison flipped at its boundary:  <  <=  >  >=  and  ==  !=  swapped
  const   an integer constant +1 / -1            (off-by-one limits, thresholds, masks)
  check   an if-condition C replaced by 0 && (C)  (the check deleted: its branch never runs)
  logic   && and || swapped

Each group of tests/mutation/targets.toml names files, functions and the tests that guard them: a ctest
regex (the cmocka tests) and optionally pytest arguments (run with FRAC_SIL_LIBRARY pointing at the mutated
libfrac_sil.so). The repository's tracked files are copied once to build/mutation/tree and configured
there; per mutant one file is rewritten, the build is incremental (the one object, the links), the tests
run, and the file is put back. Verdicts:

  KILLED     a test failed (or timed out: the timeout is 10x the unmutated run, at least 30 s)
  SURVIVED   every test passed: a missing test, or an equivalent mutant (then say so in survivors.toml)
  EXPLAINED  a survivor listed under [survivor] in tests/mutation/survivors.toml: equivalent, with the reason
  OPEN       a survivor listed under [open] there: a known test gap, recorded so that only NEW ones fail
  BROKEN     does not compile (not counted in the score; the tree is built without -Werror)

Score = killed / every compiled mutant. Exit 0 when every compiled mutant is killed, explained or a known
open survivor, 1 on a NEW survivor, 2 on bad arguments. Results: build/mutation/report.json.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
WORK = ROOT / "build" / "mutation"
TREE = WORK / "tree"
BUILD = WORK / "tree-build"
TARGETS = HERE / "targets.toml"
SURVIVORS = HERE / "survivors.toml"

_ROR = {"<": "<=", "<=": "<", ">": ">=", ">=": ">", "==": "!=", "!=": "=="}
_ROR_RE = re.compile(r"(?<![<>=!\-])(<=|>=|==|!=|<|>)(?![<>=])")
_CONST_RE = re.compile(r"(?<![\w.])(0[xX][0-9a-fA-F]+|[0-9]+)([uUlL]*)(?![\w.])")
_LOGIC_RE = re.compile(r"&&|\|\|")
_IF_RE = re.compile(r"\bif\s*\(")
_FUNC_RE = re.compile(r"^[A-Za-z_][\w \t\*]*?\b([A-Za-z_]\w*)\s*\([^;{]*?\)\s*\{", re.M | re.S)


@dataclass(frozen=True)
class Mutant:
    id: str  # group/function/operator/ordinal: stable while the function's text is unchanged
    group: str
    file: str
    function: str
    op: str
    line: int
    start: int  # offset in the file
    end: int
    old: str
    new: str


@dataclass
class Group:
    name: str
    files: list[str]
    functions: list[str]  # empty: every function of the files
    ctest: str
    pytest: list[str] = field(default_factory=list)
    targets: list[str] = field(default_factory=list)  # CMake targets to rebuild per mutant (empty: all)


def mask_non_code(text: str) -> str:
    """The text with comments, string/char literals and preprocessor lines blanked (offsets kept)."""
    out = list(text)
    pattern = re.compile(r"/\*.*?\*/|//[^\n]*|\"(?:\\.|[^\"\\\n])*\"|'(?:\\.|[^'\\\n])*'|^[ \t]*#[^\n]*(?:\\\n[^\n]*)*",
                         re.S | re.M)  # fmt: skip
    for m in pattern.finditer(text):
        for i in range(m.start(), m.end()):
            if out[i] != "\n":
                out[i] = " "
    return "".join(out)


def function_bodies(code: str) -> dict[str, tuple[int, int]]:
    """name -> (start, end) of the body (inside the braces) of each function defined at column 0."""
    bodies: dict[str, tuple[int, int]] = {}
    for m in _FUNC_RE.finditer(code):
        if m.group(1) in ("if", "while", "for", "switch", "sizeof"):
            continue
        depth, i = 1, m.end()
        while i < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[i], 0)
            i += 1
        bodies[m.group(1)] = (m.end(), i - 1)
    return bodies


def _matching_paren(code: str, open_at: int) -> int:
    depth = 0
    for i in range(open_at, len(code)):
        depth += {"(": 1, ")": -1}.get(code[i], 0)
        if depth == 0:
            return i
    return -1


def _sites(code: str, lo: int, hi: int) -> list[tuple[str, int, int, str]]:
    """(operator, start, end, replacement) of every mutation in code[lo:hi]."""
    body = code[lo:hi]
    sites: list[tuple[str, int, int, str]] = []
    for m in _ROR_RE.finditer(body):
        before = body[max(0, m.start() - 40):m.start()]
        if m.group(1) in ("<", ">") and re.search(r"#\s*include\s*$", before):
            continue
        sites.append(("ror", lo + m.start(), lo + m.end(), _ROR[m.group(1)]))
    for m in _CONST_RE.finditer(body):
        digits, suffix = m.group(1), m.group(2)
        value = int(digits, 16) if digits[:2] in ("0x", "0X") else int(digits, 10)
        if re.search(r"\[\s*$", body[:m.start()]):  # array sizes and indices: mostly compile errors / UB
            continue
        for delta in (1, -1):
            if value + delta < 0:
                continue
            new = (hex(value + delta) if digits[:2] in ("0x", "0X") else str(value + delta)) + suffix
            sites.append(("const", lo + m.start(), lo + m.end(), new))
    for m in _IF_RE.finditer(body):
        close = _matching_paren(body, m.end() - 1)
        if close > 0:
            sites.append(("check", lo + m.end(), lo + close, f"0 && ({body[m.end():close]})"))
    for m in _LOGIC_RE.finditer(body):
        sites.append(("logic", lo + m.start(), lo + m.end(), "||" if m.group(0) == "&&" else "&&"))
    return sorted(sites, key=lambda s: (s[1], s[0]))


def generate(group: Group) -> list[Mutant]:
    mutants: list[Mutant] = []
    for rel in group.files:
        text = (ROOT / rel).read_text(encoding="utf-8")
        code = mask_non_code(text)
        bodies = function_bodies(code)
        wanted = [f for f in (group.functions or sorted(bodies)) if f in bodies]
        for fn in wanted:
            lo, hi = bodies[fn]
            ordinal: dict[str, int] = {}
            for op, start, end, new in _sites(code, lo, hi):
                ordinal[op] = ordinal.get(op, 0) + 1
                mutants.append(Mutant(f"{group.name}/{fn}/{op}{ordinal[op]}", group.name, rel, fn, op,
                                      text.count("\n", 0, start) + 1, start, end, text[start:end], new))  # fmt: skip
    return mutants


def load_groups(path: Path) -> list[Group]:
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    return [Group(name, list(g["files"]), list(g.get("functions", [])), str(g["ctest"]), list(g.get("pytest", [])),
                  list(g.get("targets", []))) for name, g in doc.get("group", {}).items()]  # fmt: skip


def load_survivors(path: Path) -> tuple[dict[str, str], dict[str, str]]:
    """([survivor]: equivalent mutants with the reason, [open]: known test gaps with a note)."""
    if not path.exists():
        return {}, {}
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    return ({k: str(v) for k, v in doc.get("survivor", {}).items()},
            {k: str(v) for k, v in doc.get("open", {}).items()})  # fmt: skip


def _run(cmd: list[str], timeout: float, env: dict[str, str] | None = None) -> tuple[int, str, float]:
    t0 = time.monotonic()
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=TREE)
    except subprocess.TimeoutExpired:
        return 124, "timeout", time.monotonic() - t0
    return res.returncode, res.stdout + res.stderr, time.monotonic() - t0


def tree_patch(rel: str, data: bytes) -> bytes:
    """The tree's copy of a file: warnings stay on, but not as errors (a mutant such as `a && b || c` draws
    -Wparentheses; it must be tested, not reported as not compiling)."""
    if rel == "firmware/cmake/frac_build_flags.cmake":
        return data.replace(b"\n    -Werror\n", b"\n")
    return data


class Rig:
    """The copied tree and its build: one configure, incremental builds per mutant."""

    def __init__(self, jobs: int, mutated_files: set[str], targets: list[str]) -> None:
        self.jobs = jobs
        files = subprocess.run(["git", "ls-files", "-z"], capture_output=True, cwd=ROOT, check=True).stdout
        for rel in filter(None, files.decode().split("\0")):
            src, dst = ROOT / rel, TREE / rel
            if not src.is_file():
                continue
            data = tree_patch(rel, src.read_bytes())
            if not dst.exists() or dst.read_bytes() != data:
                dst.parent.mkdir(parents=True, exist_ok=True)
                dst.write_bytes(data)  # a new mtime: make rebuilds what a killed run left mutated
                shutil.copymode(src, dst)
        for rel in mutated_files:  # a killed earlier run may have left objects built from a mutant
            os.utime(TREE / rel)
        if not (BUILD / "CMakeCache.txt").exists():
            subprocess.run(["cmake", "-S", str(TREE), "-B", str(BUILD), "-DCMAKE_BUILD_TYPE=Debug",
                            "-DCMAKE_C_COMPILER=gcc"], check=True, capture_output=True)  # fmt: skip
        self.targets = [a for t in targets for a in ("--target", t)]  # empty: everything
        rc, out, _ = _run(["cmake", "--build", str(BUILD), "-j", str(jobs), *self.targets], 1800)
        if rc != 0:
            raise SystemExit(f"auto_mutate: the unmutated tree does not build:\n{out[-2000:]}")
        self.baseline: dict[str, float] = {}

    def library(self) -> Path:
        libs = sorted(BUILD.rglob("libfrac_sil.so"))
        if not libs:
            raise SystemExit("auto_mutate: no libfrac_sil.so in the mutation build")
        return libs[0]

    def tests(self, group: Group, timeout: float) -> tuple[int, str]:
        """0 all passed, 1 a test failed, 124 timed out; and the first failing test's name."""
        rc, out, _ = _run(["ctest", "--test-dir", str(BUILD), "-R", group.ctest, "--stop-on-failure",
                           "-j", str(self.jobs), "--timeout", str(int(timeout))], timeout + 30)  # fmt: skip
        if rc != 0:
            failed = re.findall(r"\d+ - (\S+) \(", out)
            return (124 if "Timeout" in out or rc == 124 else 1), (failed[0] if failed else "ctest")
        if group.pytest:
            env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
            env["FRAC_SIL_LIBRARY"] = str(self.library())
            cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
                   *group.pytest]  # fmt: skip
            rc, out, _ = _run(cmd, timeout, env)
            if rc != 0:
                failed = re.findall(r"^FAILED \S+::(\S+)", out, flags=re.M)
                return (124 if rc == 124 else 1), (failed[0] if failed else f"pytest exit {rc}")
        return 0, ""

    def group_targets(self, group: Group) -> list[str]:
        names = group.targets + (["frac_sil"] if group.pytest and group.targets else [])
        return [a for t in names for a in ("--target", t)]

    def timeout_for(self, group: Group) -> float:
        """10x the unmutated tests' time (at least 30 s): a mutant that loops forever is killed, a slow
        machine is not mistaken for one."""
        if group.name not in self.baseline:
            rc, out, _ = _run(["cmake", "--build", str(BUILD), "-j", str(self.jobs), *self.group_targets(group)], 1800)
            if rc != 0:  # the previous mutant's objects are rebuilt from the restored source first
                raise SystemExit(f"auto_mutate: the unmutated tree does not build:\n{out[-2000:]}")
            t0 = time.monotonic()
            rc, why = self.tests(group, 1800)
            if rc != 0:
                raise SystemExit(f"auto_mutate: group {group.name}: the UNMUTATED tests fail ({why})")
            self.baseline[group.name] = time.monotonic() - t0
        return max(30.0, 10 * self.baseline[group.name])

    def verdict(self, m: Mutant, group: Group) -> tuple[str, str]:
        path = TREE / m.file
        original = path.read_text(encoding="utf-8")
        timeout = self.timeout_for(group)
        try:
            path.write_text(original[:m.start] + m.new + original[m.end:], encoding="utf-8")
            rc, out, _ = _run(["cmake", "--build", str(BUILD), "-j", str(self.jobs), *self.group_targets(group)], 600)
            if rc != 0:
                err = next((ln for ln in out.splitlines() if "error" in ln), "build failed")
                return "BROKEN", err.strip()[:160]
            rc, why = self.tests(group, timeout)
        finally:
            path.write_text(original, encoding="utf-8")  # a new mtime: the next build recompiles it
        if rc == 0:
            return "SURVIVED", ""
        return "KILLED", (f"timeout after {timeout:.0f} s" if rc == 124 else why)

    def restore(self) -> None:
        _run(["cmake", "--build", str(BUILD), "-j", str(self.jobs), *self.targets], 1800)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--group", action="append", help="only this group of targets.toml (repeatable)")
    ap.add_argument("--file", action="append", help="ad hoc: a repository-relative C file (repeatable)")
    ap.add_argument("--function", action="append", default=[], help="ad hoc: a function of --file (repeatable)")
    ap.add_argument("--ctest", default="", help="ad hoc: ctest -R regex of the tests that guard --file")
    ap.add_argument("--pytest", nargs="*", default=[], help="ad hoc: pytest arguments run after ctest")
    ap.add_argument("--target", action="append", default=[], help="ad hoc: CMake target to rebuild (default: all)")
    ap.add_argument("--op", action="append", choices=["ror", "const", "check", "logic"], help="only these operators")
    ap.add_argument("--mutant", action="append", default=[], help="only the mutant with this id (repeatable)")
    ap.add_argument("--sample", type=int, default=0, help="test N mutants drawn at random (0: all)")
    ap.add_argument("--seed", type=int, default=0, help="random seed of --sample (default: %(default)s)")
    ap.add_argument("--list", action="store_true", help="print the mutants and exit")
    ap.add_argument("--jobs", type=int, default=2, help="build and ctest parallelism (default: %(default)s)")
    ap.add_argument("--report", type=Path, default=WORK / "report.json", help="JSON report (default: %(default)s)")
    args = ap.parse_args(argv)

    if args.file:
        if not args.ctest:
            ap.error("--file needs --ctest (the tests that must kill its mutants)")
        bad = [f for f in args.file if not (ROOT / f).is_file()]
        if bad:
            ap.error(f"no such file: {', '.join(bad)}")
        groups = [Group("adhoc", args.file, args.function, args.ctest, args.pytest, args.target)]
    else:
        groups = load_groups(TARGETS)
        if args.group:
            unknown = set(args.group) - {g.name for g in groups}
            if unknown:
                ap.error(f"unknown group(s) {', '.join(sorted(unknown))} (known: {', '.join(g.name for g in groups)})")
            groups = [g for g in groups if g.name in args.group]
    by_name = {g.name: g for g in groups}
    mutants = [m for g in groups for m in generate(g) if not args.op or m.op in args.op]
    for g in groups:
        defined = {fn for rel in g.files for fn in function_bodies(mask_non_code((ROOT / rel).read_text("utf-8")))}
        lost = [f for f in g.functions if f not in defined]
        if lost:
            print(f"auto_mutate: group {g.name}: {', '.join(lost)} not defined in {', '.join(g.files)} "
                  "(renamed or gone? update tests/mutation/targets.toml)", file=sys.stderr)  # fmt: skip
            return 2
    if args.mutant:
        unknown = set(args.mutant) - {m.id for m in mutants}
        if unknown:
            ap.error(f"no mutant {', '.join(sorted(unknown))} (see --list)")
        mutants = [m for m in mutants if m.id in args.mutant]
    if args.sample and args.sample < len(mutants):
        mutants = sorted(random.Random(args.seed).sample(mutants, args.sample), key=lambda m: m.id)
    if args.list:
        for m in mutants:
            print(f"{m.id:<48} {m.file}:{m.line}  {m.old!r} -> {m.new!r}")
        print(f"{len(mutants)} mutants")
        return 0

    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # SIGTERM too puts the mutated file back
    survivors, known_gaps = load_survivors(SURVIVORS)
    WORK.mkdir(parents=True, exist_ok=True)
    lock = (WORK / ".lock").open("w")  # one run at a time owns build/mutation/tree
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        print("auto_mutate: another run holds build/mutation/.lock; waiting for it", file=sys.stderr, flush=True)
        fcntl.flock(lock, fcntl.LOCK_EX)
    t0 = time.monotonic()
    used = [g for g in groups if any(m.group == g.name for m in mutants)]
    targets: list[str] = []  # the initial build: every target the groups need (any group without a list: all)
    if all(g.targets for g in used):
        sil = {"frac_sil"} if any(g.pytest for g in used) else set()
        targets = sorted({t for g in used for t in g.targets} | sil)
    rig = Rig(args.jobs, {m.file for m in mutants}, targets)
    results = []
    try:
        for i, m in enumerate(mutants, 1):
            v, why = rig.verdict(m, by_name[m.group])
            if v == "SURVIVED" and m.id in survivors:
                v, why = "EXPLAINED", survivors[m.id]
            elif v == "SURVIVED" and m.id in known_gaps:
                v, why = "OPEN", known_gaps[m.id]
            results.append({**asdict(m), "verdict": v, "why": why})
            print(f"[{i}/{len(mutants)} {time.monotonic() - t0:.0f}s] {v:<9} {m.id:<44} {m.file}:{m.line} "
                  f"{m.old!r}->{m.new!r} {why}", flush=True)  # fmt: skip
    finally:
        rig.restore()
    n = {k: sum(r["verdict"] == k for r in results) for k in ("KILLED", "SURVIVED", "OPEN", "EXPLAINED", "BROKEN")}
    scored = n["KILLED"] + n["SURVIVED"] + n["OPEN"] + n["EXPLAINED"]
    score = n["KILLED"] / scored if scored else 1.0
    args.report.parent.mkdir(parents=True, exist_ok=True)
    args.report.write_text(json.dumps({"counts": n, "score": score, "seconds": round(time.monotonic() - t0, 1),
                                       "mutants": results}, indent=1) + "\n", encoding="utf-8")  # fmt: skip
    print(f"mutation score {100 * score:.1f} %: {n['KILLED']} killed, {n['SURVIVED']} NEW survivors, "
          f"{n['OPEN']} known open survivors, {n['EXPLAINED']} equivalent, {n['BROKEN']} not compiling, "
          f"in {time.monotonic() - t0:.0f} s (report {args.report})")  # fmt: skip
    return 0 if n["SURVIVED"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
