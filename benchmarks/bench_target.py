"""Cost of the FRAC law and of the ECU application on Cortex-M4 and Cortex-M0+ (QEMU), in instructions.

Method: the suite images of firmware/ports/cortex-m run under ``qemu-system-arm -icount shift=3``,
where virtual time advances 2^3 ns per executed instruction; SysTick (CLKSOURCE = CPU clock) counts
virtual time, so instructions = ticks x (1e9 / f_SysTick) / 2^3 (5 per tick on mps2-an386, 7.8125 on
microbit). Each 4-corner step is measured on its own (frac_cost_measure, one call, net of an empty
call): resolution +-2 ticks = +-10 instructions (M4), +-16 (M0). The self-check K lines of each run
validate the counter on loops of known length. docs/porting.md ("Cost measurement") has the details.

* ``step4``: ``frac_controller_step`` for 4 corners (inputs already in the law's formats);
* ``raw2q4``: the 4 x ``frac_input_from_raw`` conversions of the DBC raw values before it
  (data-independent: min / max / mean only; the headline adds its mean to the step's median);
* ``app_cycle``: the ECU application per control period: 4 sensor frames through
  ``frac_app_on_frame`` (lockstep; the 4th runs the step) + ActuatorCmd packed, sealed and sent
  (every 10th cycle also the 3 status frames: that is the maximum);
* stack: paint-and-scan peak of one step (``step4``) / of the stepping frame's receive path.

Inputs: the recorded vectors of firmware/ports/cortex-m/suites/frac_target_vectors.c (closed-loop
ramp, bump, ISO 8608 class C; saturating edges), statistics min / median / max / mean over the steps
of each case. The M0+ build (``-mcpu=cortex-m0plus``) runs on QEMU's Cortex-M0 (microbit): the
instruction counts are those of the M0+ (same ISA), cycle counts would differ.

Run:  .venv/bin/python benchmarks/bench_target.py [--build-root build] [--no-build] [--json FILE]
(builds build/target-{host,cm4,cm0} with tests/target/compare-host-target.sh unless --no-build).
Every run also writes BUILD_ROOT/bench_target.json (read by ``frac report``): the date and commit, the
headline instructions, flash and static RAM of the budget groups in the ECU app image (from its linker
map, as scripts/frac_size_report.py counts them) and the measured stack.
Targets (docs/porting.md): step4 + raw2q4 <= 4000 instructions on M4, <= 15000 on M0+.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN_QEMU = ROOT / "tests" / "target" / "run-qemu.sh"
COMPARE = ROOT / "tests" / "target" / "compare-host-target.sh"
TARGETS = {"cm4": ("Cortex-M4", 4000), "cm0": ("Cortex-M0+", 15000)}
IMAGES = ("frac_law_vectors", "frac_app_cycle")
C_RE = re.compile(r"^C (\w+)\.(\w+)\.(\w+) (\d+) (\d+) (\d+)$")
S_RE = re.compile(r"^S (\w+)\.(\w+) (\d+)$")
K_RE = re.compile(r"^K (\d+) (\d+) (\d+)$")
COLUMNS = (("min", 14), ("median", 8), ("max", 7), ("mean", 7))
SIZE_SCRIPT = ROOT / "firmware" / "ports" / "cortex-m" / "scripts" / "frac_size_report.py"
BUDGETS = ROOT / "firmware" / "ports" / "cortex-m" / "budgets.json"
#: budget groups reported, and the image whose map they are counted in
SIZE_GROUPS = {"controller": "frac_app_cycle", "ecu_app": "frac_app_cycle"}

# figures[target][what][case][stat] = instructions; stack[target][what][case] = bytes
Figures = dict[str, dict[str, dict[str, dict[str, int]]]]


def run_image(elf: Path) -> str:
    res = subprocess.run(["bash", str(RUN_QEMU), str(elf)], capture_output=True, text=True, timeout=300)
    if res.returncode != 0:
        sys.exit(f"bench_target: {elf.name} exited {res.returncode}:\n{res.stdout[-2000:]}{res.stderr[-2000:]}")
    return res.stdout


def parse(text: str, figures: dict[str, dict[str, dict[str, int]]], stack: dict[str, dict[str, int]]) -> list[str]:
    checks = []
    for line in text.splitlines():
        m = C_RE.match(line)
        if m:
            what, case, stat = m.group(1), m.group(2), m.group(3)
            figures.setdefault(what, {}).setdefault(case, {})[stat] = int(m.group(4))
            continue
        m = S_RE.match(line)
        if m:
            stack.setdefault(m.group(1), {})[m.group(2)] = int(m.group(3))
            continue
        m = K_RE.match(line)
        if m:
            checks.append(f"{m.group(1)}:{m.group(2)}->{m.group(3)}")
    return checks


def group_sizes(build_root: Path, target: str) -> dict[str, dict[str, int | None]]:
    """Flash and static RAM (bytes) of each :data:`SIZE_GROUPS` group in its image's map, with the budgets."""
    spec = importlib.util.spec_from_file_location("frac_size_report", SIZE_SCRIPT)
    assert spec is not None and spec.loader is not None
    size_report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(size_report)
    groups = json.loads(BUDGETS.read_text())["groups"]
    out: dict[str, dict[str, int | None]] = {}
    for name, image in SIZE_GROUPS.items():
        mods, _ = size_report.sizes_from_map(build_root / f"target-{target}" / f"{image}.map")
        members = [m for m in mods if any(size_report.fnmatch.fnmatchcase(m, p) for p in groups[name]["modules"])]
        total = {k: sum(mods[m][k] for m in members) for k in size_report.CLASSES}
        out[name] = {"flash": size_report.flash_of(total), "ram": size_report.ram_of(total),
                     "flash_max": groups[name].get("flash_max"), "ram_max": groups[name].get("ram_max")}  # fmt: skip
    return out


#: context structs (RAM the integrator allocates): symbol pattern -> image
STATE_SYMBOLS = {"frac_state_law": "frac_law_vectors", "frac_state_app": "frac_app_cycle"}


def state_sizes(build_root: Path, target: str) -> dict[str, int]:
    """Bytes of the law's and the ECU app's context structs (the suites' static instances, ``nm -S``)."""
    out = {}
    for symbol, image in STATE_SYMBOLS.items():
        res = subprocess.run(["arm-none-eabi-nm", "-S", str(build_root / f"target-{target}" / f"{image}.elf")],
                             capture_output=True, text=True, check=True)  # fmt: skip
        sizes = [int(parts[1], 16) for parts in (line.split() for line in res.stdout.splitlines())
                 if len(parts) == 4 and parts[3] == symbol]  # fmt: skip
        out[symbol] = sum(sizes)
    return out


def headline(figures: Figures) -> dict[str, dict[str, int]]:
    """Per target: the 4-corner step from raw (step4 + raw2q4), median on ISO 8608 C and max over all cases."""
    out = {}
    for t in TARGETS:
        step, conv = figures[t]["step4"], figures[t]["raw2q4"]
        out[t] = {"median_iso8608c": step["iso8608c_fuzzy"]["median"] + conv["iso8608c_fuzzy"]["mean"],
                  "max_all_cases": max(step[c]["max"] + conv[c]["max"] for c in step),
                  "target_max": TARGETS[t][1]}  # fmt: skip
    return out


def commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                              text=True, check=True, timeout=10).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build-root", type=Path, default=ROOT / "build", help="where build/target-* live")
    ap.add_argument("--no-build", action="store_true", help="use the existing builds")
    ap.add_argument("--json", type=Path, help="also write every figure as JSON here")
    args = ap.parse_args(argv)

    if not args.no_build:
        res = subprocess.run(["bash", str(COMPARE), "-B", str(args.build_root)], capture_output=True, text=True)
        if res.returncode != 0:
            sys.exit(f"bench_target: build/compare failed:\n{res.stdout}{res.stderr}")

    figures: Figures = {}
    stacks: dict[str, dict[str, dict[str, int]]] = {}
    selfcheck: dict[str, list[str]] = {}
    for target in TARGETS:
        figures[target], stacks[target] = {}, {}
        for image in IMAGES:
            elf = args.build_root / f"target-{target}" / f"{image}.elf"
            if not elf.is_file():
                sys.exit(f"bench_target: {elf} missing (build it, or drop --no-build)")
            selfcheck[f"{target}/{image}"] = parse(run_image(elf), figures[target], stacks[target])

    print(__doc__.splitlines()[0])
    print("method: QEMU 7.2 -icount shift=3 + SysTick; every step measured alone (+-10 instr M4, +-16 M0)")
    for key, k in selfcheck.items():
        print(f"counter self-check {key}: {' '.join(k)}  (n:expected->measured)")
    for what, title in (("step4", "frac_controller_step, 4 corners"), ("raw2q4", "4 x frac_input_from_raw"),
                        ("app_cycle", "ECU app: 4 sensor frames rx + step + ActuatorCmd tx")):
        print(f"\n{what}: {title} (instructions per call)")
        print(f"  {'case':<20}" + "".join(f"{TARGETS[t][0] + ' min/med/max/mean':>36}" for t in TARGETS))
        cases = list(figures["cm4"].get(what, {}))
        for case in cases:
            row = f"  {case:<20}"
            for t in TARGETS:
                f = figures[t].get(what, {}).get(case, {})
                row += "".join(f"{f.get(k, '-')!s:>{w}}" for k, w in COLUMNS)
            print(row)

    print("\nheadline: 4-corner step from raw (step4 + raw2q4), fuzzy mode, recorded road vectors")
    for t, (name, target_max) in TARGETS.items():
        step, conv = figures[t]["step4"], figures[t]["raw2q4"]
        road = [c for c in ("ramp_fuzzy", "bump_fuzzy", "iso8608c_fuzzy") if c in step]
        worst = max(step[c]["max"] + conv[c]["max"] for c in road)
        med = step["iso8608c_fuzzy"]["median"] + conv["iso8608c_fuzzy"]["mean"]
        worst_all = max(step[c]["max"] + conv[c]["max"] for c in step)
        verdict = "within" if worst_all <= target_max else "MISSES"
        print(f"  {name:<11} median {med:>6} (ISO 8608 C)  max {worst:>6} (roads)  max {worst_all:>6} (all cases)"
              f"  target <= {target_max}: {verdict}")
    print("\nstack (bytes, measured on target, paint-and-scan)")
    for t, (name, _) in TARGETS.items():
        parts = [f"{what} {max(v.values())}" for what, v in stacks[t].items()]
        print(f"  {name:<11} " + ", ".join(parts))

    doc = {"generator": "benchmarks/bench_target.py", "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "commit": commit(), "targets": {t: name for t, (name, _) in TARGETS.items()}, "headline": headline(figures),
           "sizes": {t: group_sizes(args.build_root, t) for t in TARGETS},
           "state_bytes": {t: state_sizes(args.build_root, t) for t in TARGETS}, "figures": figures, "stack": stacks,
           "selfcheck": selfcheck}  # fmt: skip
    text = json.dumps(doc, indent=1, sort_keys=True) + "\n"
    (args.build_root / "bench_target.json").write_text(text)
    if args.json:
        args.json.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
