#!/usr/bin/env python3
"""Worst-case stack depth from GCC's -fstack-usage / -fcallgraph-info=su output.

Compile with  -fstack-usage -fcallgraph-info=su  (the Cortex-M CMake project does):
GCC then writes next to each object file
  X.su   one line per function: "file:line:col:name<TAB>bytes<TAB>static|dynamic[,bounded]"
  X.ci   the TU's call graph (VCG text): a node per function with the same stack
         figure, a node per called external function, an edge per call site.

This script merges all .ci (and .su) files found under the given paths, then for
every function computes

    depth(f) = frame(f) + max(depth(callee) for each callee of f)

(the frame already includes the pushed return address and callee-saved registers).
Callees without stack data (libgcc/newlib helpers written in assembly) take the
value from the budgets file's "stack.external" table, else 0 and are listed as
"unknown". Indirect calls (__indirect_call), recursion and dynamic frames
(alloca/VLA) make the bound unsafe and are reported.

Functions are matched by their plain name (static functions too; the .ci title of
a static function is "file:name").

  frac_stack_report.py [--budgets budgets.json] [--cpu CPU] [--root PATTERN ...] [--max BYTES] PATH...

With roots (from --root or budgets "stack.roots", fnmatch patterns on function
names) each matching function's depth is checked against --max / "stack.max_bytes".
"stack.roots" may also map each pattern to its own budget in bytes
({"frac_controller_step": 512, "frac_app_on_frame": 768}). A pattern listed in
"stack.required_roots" that matches no function fails the check (a build tree
without the library's .ci/.su files must not pass silently).

Indirect calls (function pointers) are resolved with budgets "stack.indirect":
{"<caller>": ["<callee pattern>", ...]} - the caller's indirect call sites are
taken to reach any function whose name matches a pattern (defined functions or
"stack.external" entries, e.g. a stack allowance "frac_port.send" for the
integrator's transmit callback). An indirect call without such an entry is
reported (unsafe bound).

Exit status: 0 ok, 1 over budget (or unsafe with --strict), 2 usage error.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

NODE_RE = re.compile(r'^node:\s*\{\s*title:\s*"([^"]*)"\s*label:\s*"([^"]*)"(.*)\}\s*$')
EDGE_RE = re.compile(r'^edge:\s*\{\s*sourcename:\s*"([^"]*)"\s*targetname:\s*"([^"]*)"')
BYTES_RE = re.compile(r"(\d+) bytes \(([a-z,]+)\)")
SU_RE = re.compile(r"^(.*):(\d+):(\d+):(\S+)\t(\d+)\t(\S+)$")
INDIRECT = "__indirect_call"


@dataclass
class Func:
    key: str  # .ci title (unique-ish)
    name: str  # plain function name
    loc: str = ""
    frame: int | None = None  # None: no stack data (external / assembly)
    qual: str = ""
    callees: set[str] = field(default_factory=set)


def parse_ci(path: Path, funcs: dict[str, Func], warnings: list[str]) -> None:
    for line in path.read_text(errors="replace").splitlines():
        m = NODE_RE.match(line)
        if m:
            title, label = m.group(1), m.group(2)
            parts = label.split("\\n")
            name = parts[0]
            loc = parts[1] if len(parts) > 1 else ""
            bm = BYTES_RE.search(label)
            f = funcs.get(title)
            if f is None:
                f = funcs[title] = Func(title, name, loc)
            if bm:
                frame = int(bm.group(1))
                if f.frame is not None and f.frame != frame:
                    warnings.append(f"{name}: two definitions ({f.frame} and {frame} bytes), using the larger")
                f.frame = max(frame, f.frame or 0)
                f.qual = bm.group(2)
                f.loc = loc
            continue
        m = EDGE_RE.match(line)
        if m:
            src, dst = m.group(1), m.group(2)
            funcs.setdefault(src, Func(src, src.rsplit(":", 1)[-1])).callees.add(dst)


def parse_su(path: Path, su: dict[str, tuple[int, str, str]]) -> None:
    for line in path.read_text(errors="replace").splitlines():
        m = SU_RE.match(line)
        if m:
            name = m.group(4)
            su[name] = (max(int(m.group(5)), su.get(name, (0, "", ""))[0]), m.group(6), f"{m.group(1)}:{m.group(2)}")


def collect(paths: list[Path]):
    ci_files: list[Path] = []
    su_files: list[Path] = []
    for p in paths:
        if p.is_dir():
            ci_files += sorted(p.rglob("*.ci"))
            su_files += sorted(p.rglob("*.su"))
        elif p.suffix == ".ci":
            ci_files.append(p)
        elif p.suffix == ".su":
            su_files.append(p)
        else:
            sys.exit(f"frac_stack_report: not a directory, .ci or .su file: {p}")
    return ci_files, su_files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="+", type=Path, help="build directories or .ci/.su files")
    ap.add_argument("--budgets", type=Path)
    ap.add_argument("--root", action="append", default=[], help="fnmatch pattern of functions to check")
    ap.add_argument("--max", type=int, help="stack budget in bytes for each root")
    ap.add_argument("--top", type=int, default=15, help="list the N deepest functions")
    ap.add_argument("--cpu", help="apply budgets stack.external_by_cpu[CPU] (e.g. cortex-m0plus)")
    ap.add_argument("--strict", action="store_true", help="fail on unknown callees, indirect calls, recursion")
    args = ap.parse_args(argv)

    budgets = json.loads(args.budgets.read_text()).get("stack", {}) if args.budgets else {}
    externals: dict[str, int] = {k: int(v) for k, v in budgets.get("external", {}).items()}
    if args.cpu:
        externals.update({k: int(v) for k, v in budgets.get("external_by_cpu", {}).get(args.cpu, {}).items()})
    default_limit = args.max if args.max is not None else budgets.get("max_bytes")
    cfg_roots = budgets.get("roots", [])
    root_limits: dict[str, int | None] = (
        {p: default_limit for p in args.root}
        if args.root
        else {p: int(v) for p, v in cfg_roots.items()}
        if isinstance(cfg_roots, dict)
        else {p: default_limit for p in cfg_roots}
    )
    roots = list(root_limits)
    limit = default_limit
    indirect: dict[str, list[str]] = {k: list(v) for k, v in budgets.get("indirect", {}).items()}
    required_roots: list[str] = [] if args.root else list(budgets.get("required_roots", []))

    ci_files, su_files = collect(args.paths)
    warnings: list[str] = []
    funcs: dict[str, Func] = {}
    for f in ci_files:
        parse_ci(f, funcs, warnings)
    su: dict[str, tuple[int, str, str]] = {}
    for f in su_files:
        parse_su(f, su)
    if not ci_files and not su_files:
        print("frac_stack_report: no .ci/.su files found (compile with -fstack-usage -fcallgraph-info=su)")
        return 2

    # .su-only functions (TUs built without -fcallgraph-info): frame, no edges.
    by_name: dict[str, list[str]] = {}
    for key, fn in funcs.items():
        by_name.setdefault(fn.name, []).append(key)
    for name, (frame, qual, loc) in su.items():
        base = name.split(".")[0]  # emit_binop.constprop -> keep both forms
        if name not in by_name and base not in by_name:
            funcs[name] = Func(name, name, loc, frame, qual)
            by_name.setdefault(name, []).append(name)

    def resolve(title: str) -> Func | None:
        """An edge target: a defined node with that title, else a definition of that name."""
        f = funcs.get(title)
        if f is not None and f.frame is not None:
            return f
        name = title.rsplit(":", 1)[-1]
        for k in by_name.get(name, []):
            if funcs[k].frame is not None:
                return funcs[k]
        return f

    memo: dict[str, tuple[int, list[str], set[str]]] = {}
    active: set[str] = set()

    def depth(fn: Func) -> tuple[int, list[str], set[str]]:
        """(bytes, worst path, issues) for fn."""
        if fn.key in memo:
            return memo[fn.key]
        if fn.key in active:
            return 0, [fn.name + " (recursion)"], {f"recursion through {fn.name}"}
        active.add(fn.key)
        issues: set[str] = set()
        own = fn.frame
        if own is None:
            plain = fn.name[len("__builtin_") :] if fn.name.startswith("__builtin_") else fn.name
            if plain in externals:
                own = externals[plain]
            else:
                own = 0
                issues.add(f"unknown stack of {fn.name}")
        if fn.qual.startswith("dynamic"):
            issues.add(f"dynamic frame in {fn.name} ({fn.qual})")
        best, best_path = 0, []
        targets: list[Func] = []
        for c in sorted(fn.callees):
            if c == INDIRECT:
                pats = indirect.get(fn.name)
                if not pats:
                    issues.add(f"indirect call in {fn.name}")
                    continue
                hits = [funcs[k] for n, keys in sorted(by_name.items()) for k in keys
                        if funcs[k].frame is not None and any(fnmatch.fnmatchcase(n, p) for p in pats)]
                hits += [Func(n, n) for n in sorted(externals) if any(fnmatch.fnmatchcase(n, p) for p in pats)]
                if not hits:
                    issues.add(f"indirect call in {fn.name}: no function matches {pats}")
                targets += hits
                continue
            cf = resolve(c)
            targets.append(cf if cf is not None else Func(c, c))
        for cf in targets:
            d, p, iss = depth(cf)
            issues |= iss
            if d > best:
                best, best_path = d, p
        active.discard(fn.key)
        res = (own + best, [f"{fn.name}({own})", *best_path], issues)
        memo[fn.key] = res
        return res

    defined = [f for f in funcs.values() if f.frame is not None]
    rows = sorted(((depth(f), f) for f in defined), key=lambda r: (-r[0][0], r[1].name))
    print(f"frac_stack_report: {len(ci_files)} .ci, {len(su_files)} .su files, {len(defined)} functions")
    print(f"\n  {'function':<36}{'frame':>7}{'worst':>8}  worst path")
    for (d, path, _iss), f in rows[: args.top]:
        print(f"  {f.name:<36}{f.frame:>7}{d:>8}  {' > '.join(path)}")
    for w in sorted(set(warnings)):
        print(f"  warning: {w}")

    failures: list[str] = []
    if roots:
        print(f"\nroots (budget in bytes per root; default {limit if limit is not None else '-'})")
        matched = []
        for r, f in rows:
            pats = [p for p in roots if fnmatch.fnmatchcase(f.name, p)]
            if pats:
                matched.append((r, f, root_limits[pats[0]]))
        if not matched:
            print(f"  no function matches {roots}")
        for p in required_roots:
            if not any(fnmatch.fnmatchcase(f.name, p) for _r, f, _lim in matched):
                print(f"  {p:<36}   FAIL (required root, not found)")
                failures.append(f"{p}: required root not found in the .ci/.su files")
        for (d, path, iss), f, lim in matched:
            ok = lim is None or d <= lim
            flag = "ok" if ok else "OVER"
            print(f"  {f.name:<36}{d:>6} /{lim if lim is not None else '-':>5} {flag}  {' > '.join(path)}")
            for i in sorted(iss):
                print(f"      note: {i}")
            if not ok:
                failures.append(f"{f.name}: {d} > {lim} bytes")
            if args.strict and iss:
                failures.append(f"{f.name}: unsafe bound ({'; '.join(sorted(iss))})")
    if failures:
        print("\nfrac_stack_report: FAIL")
        for f in failures:
            print(f"  {f}")
        return 1
    print("\nfrac_stack_report: OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
