#!/usr/bin/env python3
"""Coverage figures and gates: gcovr over firmware/src (C tests + Python tests together) and host/frac.

    .venv/bin/python tests/coverage/check_coverage.py [--build build/ci-gcc] [--python build/coverage/python.json]

Inputs: a gcc build configured with --coverage (the c_gcc stage of .ci/test.sh: build/ci-gcc) in which the
C tests (ctest) and the Python tests (pytest with FRAC_SIL_LIBRARY = that build's libfrac_sil.so) have run,
and the pytest-cov JSON report of host/frac from the same pytest run. Writes build/coverage/: c.json (gcovr
summary), c/index.html (annotated sources), and prints one line per gated figure:

    <what>: <measured> % (gate <gate> %, target <target> %)  ok | BELOW GATE | below target

The gates (tests/coverage/gates.toml) are the enforced minimum, set a little below the measured figures, so a
drop fails CI; the targets are the goals of the safety case (issue 11), reported but not enforced until a gate
reaches them. Exit 0 every gate held, 1 a figure is below its gate, 2 inputs missing.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GATES = Path(__file__).resolve().parent / "gates.toml"
OUT = ROOT / "build" / "coverage"


def gcovr_summary(build: Path) -> dict[str, dict[str, float]]:
    """{"total" | "<file>": {"lines": %, "branches": %}} of firmware/src, from gcovr."""
    exe = shutil.which("gcovr") or str(Path(sys.executable).with_name("gcovr"))
    (OUT / "c").mkdir(parents=True, exist_ok=True)
    cmd = [exe, "--root", str(ROOT), "--filter", str(ROOT / "firmware" / "src"),
           "--exclude-unreachable-branches", "--gcov-ignore-parse-errors=negative_hits.warn_once_per_file",
           "--json-summary", str(OUT / "c.json"), "--html-details", str(OUT / "c" / "index.html"), "--print-summary",
           str(build)]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if res.returncode != 0:
        raise SystemExit(f"check_coverage: gcovr failed ({res.returncode}): {res.stderr.strip()[-600:]}")
    doc = json.loads((OUT / "c.json").read_text(encoding="utf-8"))
    figures = {"total": {"lines": float(doc["line_percent"]), "branches": float(doc["branch_percent"])}}
    for f in doc["files"]:
        figures[f["filename"]] = {"lines": float(f["line_percent"]), "branches": float(f["branch_percent"])}
    return figures


def python_summary(path: Path) -> float:
    doc = json.loads(path.read_text(encoding="utf-8"))
    return float(doc["totals"]["percent_covered"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", type=Path, default=ROOT / "build" / "ci-gcc", help="gcc --coverage build directory")
    ap.add_argument("--python", type=Path, default=OUT / "python.json", help="pytest-cov JSON report of host/frac")
    ap.add_argument("--gates", type=Path, default=GATES, help="gates and targets (default: %(default)s)")
    args = ap.parse_args(argv)
    if not args.build.is_dir() or not any(args.build.rglob("*.gcda")):
        print(f"check_coverage: no coverage data in {args.build} (run the c_gcc and python stages first)",
              file=sys.stderr)  # fmt: skip
        return 2
    if not args.python.is_file():
        print(f"check_coverage: no {args.python} (the python stage writes it)", file=sys.stderr)
        return 2
    gates = tomllib.loads(args.gates.read_text(encoding="utf-8"))
    c = gcovr_summary(args.build)
    measured: list[tuple[str, float, dict[str, float]]] = []
    for key, spec in gates.get("c", {}).items():
        fig = c.get("total" if key == "total" else key)
        if fig is None:
            print(f"check_coverage: {key} not in the gcovr report (renamed? update {args.gates.name})", file=sys.stderr)
            return 2
        for metric in ("lines", "branches"):
            if metric in spec:
                measured.append((f"C {metric} {key}", fig[metric], spec[metric]))
    measured.append(("Python lines host/frac", python_summary(args.python), gates["python"]["lines"]))
    failed = 0
    for what, value, spec in measured:
        gate, target = float(spec["gate"]), float(spec["target"])
        state = "BELOW GATE" if value < gate else ("ok" if value >= target else "below target")
        failed += value < gate
        print(f"{what}: {value:.1f} % (gate {gate:g} %, target {target:g} %)  {state}")
    summary = {what: {"measured": round(v, 2), **{k: float(x) for k, x in s.items()}} for what, v, s in measured}
    (OUT / "gates.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    print(f"coverage reports: {OUT / 'c' / 'index.html'}, {OUT / 'python-html' / 'index.html'}; "
          f"{len(measured) - failed} of {len(measured)} gates held")  # fmt: skip
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
