#!/usr/bin/env python3
"""Build libfrac_sil.so with each mutation of tests/mutation/mutants.py and check the safety tests kill it.

    .venv/bin/python tests/mutation/run_mutants.py [NAME ...]     (all mutants without names; ~3 s each)

Every C source of the SIL library (firmware/cmake/frac_sources.cmake) is compiled once into
build/mutation/obj; per mutant only the mutated file is recompiled from a patched copy, the library
relinked, and tests/python/test_ecu_safety.py run against it (FRAC_SIL_LIBRARY, pytest -x -k <the
mutant's tests>). Prints one line per mutant (KILLED / SURVIVED / BROKEN: the patch does not apply or
does not compile) and exits 1 unless every mutant was killed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from mutants import MUTANTS, Mutant  # noqa: E402

BUILD = ROOT / "build" / "mutation"
CFLAGS = ["-std=c99", "-O1", "-fPIC", "-w", f"-I{ROOT / 'firmware/include'}", f"-I{ROOT / 'firmware/generated'}"]
SAFETY_TESTS = ROOT / "tests" / "python" / "test_ecu_safety.py"


def sil_sources() -> list[Path]:
    """Every .c named in firmware/cmake/frac_sources.cmake (core, SIL port, development key)."""
    text = (ROOT / "firmware" / "cmake" / "frac_sources.cmake").read_text(encoding="utf-8")
    return sorted({ROOT / m for m in re.findall(r"\$\{FRAC_SOURCE_ROOT\}/(\S+\.c)", text)})


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise SystemExit("run_mutants: no C compiler")
    return cc


def compile_objects() -> dict[Path, Path]:
    """The unmutated objects, compiled once (rebuilt when a source is newer)."""
    objs = {}
    (BUILD / "obj").mkdir(parents=True, exist_ok=True)
    for src in sil_sources():
        obj = BUILD / "obj" / (src.stem + ".o")
        if not obj.exists() or obj.stat().st_mtime < src.stat().st_mtime:
            subprocess.run([compiler(), *CFLAGS, "-c", str(src), "-o", str(obj)], check=True)
        objs[src] = obj
    return objs


def build_mutant(m: Mutant, objs: dict[Path, Path]) -> Path | str:
    """The mutant's library, or why it could not be built."""
    src = ROOT / m.file
    text = src.read_text(encoding="utf-8")
    if text.count(m.old) != 1:
        return f"the text to replace occurs {text.count(m.old)} times in {m.file}"
    work = BUILD / m.name
    work.mkdir(parents=True, exist_ok=True)
    patched = work / src.name
    patched.write_text(text.replace(m.old, m.new), encoding="utf-8")
    obj = work / (src.stem + ".o")
    res = subprocess.run([compiler(), *CFLAGS, f"-I{src.parent}", "-c", str(patched), "-o", str(obj)],
                         capture_output=True, text=True)  # fmt: skip
    if res.returncode != 0:
        return "does not compile: " + (res.stderr.strip().splitlines() or ["?"])[0]
    lib = work / "libfrac_sil.so"
    link = [str(obj if s == src else o) for s, o in objs.items()]
    subprocess.run([compiler(), "-shared", "-o", str(lib), *link], check=True)
    return lib


def run_tests(lib: Path, selection: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    env["FRAC_SIL_LIBRARY"] = str(lib)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-o", "addopts=", str(SAFETY_TESTS),
           "-k", selection]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)


def verdict(m: Mutant, objs: dict[Path, Path]) -> tuple[str, str]:
    built = build_mutant(m, objs)
    if isinstance(built, str):
        return "BROKEN", built
    res = run_tests(built, m.tests)
    if res.returncode == 1:
        failed = re.findall(r"^FAILED \S+::(\S+)", res.stdout, flags=re.M)
        return "KILLED", failed[0] if failed else "a test failed"
    if res.returncode == 0:
        return "SURVIVED", res.stdout.strip().splitlines()[-1] if res.stdout.strip() else ""
    return "BROKEN", f"pytest exit {res.returncode}: {(res.stdout + res.stderr).strip().splitlines()[-1:]}"


def main(argv: list[str]) -> int:
    chosen = [m for m in MUTANTS if not argv or m.name in argv]
    unknown = set(argv) - {m.name for m in MUTANTS}
    if unknown:
        print(f"run_mutants: unknown mutant(s) {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    objs = compile_objects()
    killed = 0
    t0 = time.monotonic()
    for m in chosen:
        v, why = verdict(m, objs)
        killed += v == "KILLED"
        print(f"{v:<8} {m.name:<26} [{m.rule}] {m.what}: {why}", flush=True)
    print(f"{killed}/{len(chosen)} mutants killed in {time.monotonic() - t0:.0f} s")
    return 0 if killed == len(chosen) else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
