#!/usr/bin/env python3
"""Fail if a firmware link or library uses floating point or libm.

nm-based, for CI. Inputs may be linked ELF images, static archives (.a) or
object files. For every input all symbols, defined and undefined, are checked
against the forbidden patterns:

  * ARM EABI float/double helpers   __aeabi_f*, __aeabi_d*, __aeabi_[u]i2f/d,
                                    __aeabi_[u]l2f/d, __aeabi_h2f, __aeabi_f2h
  * libgcc soft-float routines      __addsf3 __muldf3 __floatsidf __fixdfsi
                                    __extendsfdf2 __eqdf2 __unorddf2 __powidf2 ...
  * libm entry points               sqrt sqrtf exp expf log pow sin cos ... (by name)

With --map (a GNU ld map of the link) it also fails if any member of libm.a
was pulled into the link, whatever its symbols are called.
With --disasm it also fails on any VFP/MVE instruction (mnemonic v...) in the
disassembly, which catches float code built with a hard-float ABI.

Integer helpers (__aeabi_idiv, __aeabi_lmul, __aeabi_ldivmod, ...) are allowed;
they are listed as information because they matter for Cortex-M0+ cost.

Exit status: 0 clean, 1 violations found, 2 usage / tool error.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

FLOAT_SYMBOL_PATTERNS = [
    r"__aeabi_[fd]\w*",  # __aeabi_fadd, __aeabi_dmul, __aeabi_d2iz, __aeabi_fcmplt, ...
    r"__aeabi_u?[il]2[fd]",  # int/long long -> float/double
    r"__aeabi_h2f\w*",
    r"__aeabi_f2h\w*",
    r"__aeabi_d2h\w*",
    r"__gnu_[fh]2[hf]_\w+",
    r"__(add|sub|mul|div|neg)[sdtxh]f3",
    r"__(fix|fixuns)[sdtxh]f[sdt]i",
    r"__float(un)?[sdt]i[sdtxh]f",
    r"__(extend|trunc)[sdtxh]f[sdtxh]f2",
    r"__(eq|ne|lt|le|gt|ge|unord|cmp)[sdtxh]f2",
    r"__powi[sdtx]f2",
    r"__(mul|div)[sdtx]c3",
    r"__clzsf2|__clzdf2",
    r"__aeabi_cdcmp\w*|__aeabi_cfcmp\w*|__aeabi_cdrcmp\w*|__aeabi_cfrcmp\w*",
]

LIBM_GROUPS = (
    "acos asin atan atan2 cos sin tan cosh sinh tanh acosh asinh atanh sincos",
    "exp exp2 expm1 log log2 log10 log1p logb pow sqrt cbrt hypot erf erfc lgamma tgamma",
    "ceil floor trunc round lround llround rint lrint llrint nearbyint fmod remainder remquo",
    "copysign fabs fdim fmax fmin fma frexp ldexp modf scalbn scalbln ilogb nan nextafter nexttoward",
)
LIBM_NAMES = [name for group in LIBM_GROUPS for name in group.split()]

INTEGER_HELPER_RE = re.compile(
    r"^__(aeabi_(u?idiv\w*|u?ldivmod|lmul|llsl|llsr|lasr|lcmp|ulcmp|uidivmod|idivmod)|"
    r"u?divmoddi4|u?divdi3|u?moddi3|muldi3|ashldi3|ashrdi3|lshrdi3|clzsi2|clzdi2|ctzsi2|popcountsi2)$"
)


def build_forbidden(extra: list[str], allow: list[str]):
    pats = list(FLOAT_SYMBOL_PATTERNS) + list(extra)
    libm = set()
    for name in LIBM_NAMES:
        libm.add(name)
        libm.add(name + "f")
        libm.add(name + "l")
    forbidden = re.compile(r"^(" + "|".join(pats) + r")$")
    allowed = re.compile(r"^(" + "|".join(allow) + r")$") if allow else None
    return forbidden, libm, allowed


def run(cmd: list[str]) -> str:
    try:
        return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    except FileNotFoundError:
        sys.exit(f"frac_check_symbols: tool not found: {cmd[0]}")
    except subprocess.CalledProcessError as exc:
        sys.exit(f"frac_check_symbols: {' '.join(cmd)} failed:\n{exc.stderr}")


def nm_symbols(nm: str, path: Path):
    """Yield (where, type, name) for every symbol of path (archive members too)."""
    out = run([nm, "-A", "--no-sort", str(path)])
    for line in out.splitlines():
        # "file:member:00000000 T name" / "file:         U name" / "file:member: U name"
        m = re.match(r"^(.*?):\s*(?:[0-9a-fA-F]+\s+)?([A-Za-z?-])\s+(\S+)$", line)
        if not m:
            continue
        where, typ, name = m.group(1), m.group(2), m.group(3)
        yield where, typ, name


def libm_members_from_map(map_path: Path) -> list[str]:
    members = []
    text = map_path.read_text(errors="replace")
    # Section "Archive member included to satisfy reference by file (symbol)".
    head = text.split("Discarded input sections", 1)[0]
    for m in re.finditer(r"^(\S*?/?libm(?:_nano)?\.a)\(([^)]+)\)", head, re.MULTILINE):
        members.append(f"{Path(m.group(1)).name}({m.group(2)})")
    # Input sections actually kept in the image.
    body = text.split("Linker script and memory map", 1)[-1]
    for m in re.finditer(r"\S*libm(?:_nano)?\.a\(([^)]+)\)", body):
        members.append(f"libm.a({m.group(1)})")
    return sorted(set(members))


VFP_RE = re.compile(r"^\s*[0-9a-f]+:\s+(v[a-z0-9]+(?:\.[a-z0-9.]+)?)\s")


def vfp_instructions(objdump: str, path: Path) -> list[str]:
    hits = []
    func = "?"
    for line in run([objdump, "-d", "--no-show-raw-insn", str(path)]).splitlines():
        fm = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if fm:
            func = fm.group(1)
            continue
        m = VFP_RE.match(line)
        if m:
            hits.append(f"{func}: {m.group(1)}")
    return hits


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inputs", nargs="+", type=Path, help="ELF images, archives or objects")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--map", action="append", type=Path, default=[], help="GNU ld map file(s) to scan for libm.a")
    ap.add_argument("--disasm", action="store_true", help="also scan the disassembly for VFP/MVE instructions")
    ap.add_argument("--forbid", action="append", default=[], help="extra forbidden symbol regex")
    ap.add_argument("--allow", action="append", default=[], help="symbol regex to allow anyway")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)

    forbidden, libm, allowed = build_forbidden(args.forbid, args.allow)
    violations: list[str] = []
    int_helpers: dict[str, set[str]] = {}

    for path in args.inputs:
        if not path.exists():
            print(f"frac_check_symbols: missing input {path}", file=sys.stderr)
            return 2
        for where, typ, name in nm_symbols(args.nm, path):
            if allowed and allowed.match(name):
                continue
            kind = "references" if typ == "U" else "defines"
            if forbidden.match(name):
                violations.append(f"{where}: {kind} float helper {name}")
            elif name in libm and typ in "UTtWw":
                violations.append(f"{where}: {kind} libm function {name}")
            elif INTEGER_HELPER_RE.match(name):
                int_helpers.setdefault(name, set()).add(Path(where.split(":")[0]).name)
        if args.disasm:
            for hit in vfp_instructions(args.objdump, path):
                violations.append(f"{path}: FPU instruction in {hit}")

    for map_path in args.map:
        if not map_path.exists():
            print(f"frac_check_symbols: missing map {map_path}", file=sys.stderr)
            return 2
        for member in libm_members_from_map(map_path):
            violations.append(f"{map_path}: libm member linked: {member}")

    if not args.quiet:
        names = ", ".join(str(p) for p in args.inputs)
        print(f"frac_check_symbols: checked {names}")
        if int_helpers:
            print("  integer helpers used (allowed): " + ", ".join(sorted(int_helpers)))
    if violations:
        for v in sorted(set(violations)):
            print(f"  FORBIDDEN {v}")
        print(f"frac_check_symbols: FAIL ({len(set(violations))} violation(s))")
        return 1
    if not args.quiet:
        print("frac_check_symbols: OK (no floating point, no libm)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
