"""``frac replay LOG``: a recorded bus log through the ECU, its commands compared with the recorded ones."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

DESCRIPTION = """\
Replay a recorded bus log into the ECU and compare what it sends with what the log holds from the ECU.

Every frame the ECU receives (SensorFL..RR, TesterCmd, error frames) goes, in recorded order and at its
recorded time, to the ECU's C application in this process (the code of frac-ecu, with the law parameters
of --calibration). Its ActuatorCmd, EcuStatus and EcuRhoHat/EcuRhoHatD frames are compared frame by frame
with the log's. Run it after changing the calibration or the firmware: exit 0 when every frame is the
same (or ActuatorCmd forces differ by at most --tolerance-n), 1 when they differ, 2 on bad input.

Reads what python-can reads: candump .log (frac hil's default, candump -l), Vector .asc/.blf, .mf4.
Writes DIR/replay.json (counts, mismatches, the first difference, the ECU's counters) and DIR/run.json
(docs/results.md: one run per folder, --overwrite to replace it)."""

EPILOG = """\
examples:
  frac hil --road bump --out results/hil            # record a run (results/hil/bus.log)
  frac replay results/hil/bus.log                   # same firmware and calibration: identical
  frac replay results/hil/bus.log --calibration my.toml --tolerance-n 5"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``replay`` to the ``frac`` sub-commands."""
    from frac.replay import CLOCKS

    p = subparsers.add_parser("replay", help="replay a recorded bus log into the ECU and compare its commands",
                              description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("log", type=Path, metavar="LOG", help="bus log (.log, .asc, .blf, .mf4)")
    p.add_argument("--calibration", type=Path, metavar="FILE", default=None,
                   help="calibration of the replayed ECU (default: the packaged default.toml)")  # fmt: skip
    p.add_argument("--clock", choices=CLOCKS, default="cycle",
                   help="ECU clock: 'cycle' rounds the log's time down to the control period (lockstep "
                        "logs, default); 'frame' uses each frame's own time (real-time or car logs)")  # fmt: skip
    p.add_argument("--tolerance-n", type=float, default=0.0, metavar="N",
                   help="largest ActuatorCmd force difference still accepted, N (default 0: bit-exact)")  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("results/replay"), metavar="DIR",
                   help="output folder for replay.json and run.json (default: results/replay)")  # fmt: skip
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run in a non-empty output folder (deletes only the files its run.json lists)")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from frac.calibration import load_calibration
    from frac.cli import CliError, results_dir
    from frac.replay import ReplayError, read_log, replay
    from frac.results_dir import json_clean, write_json_atomic
    from frac.sil.library import SilError
    from frac.sil.params import make_params

    if not (0 <= args.tolerance_n < float("inf")):
        raise CliError(f"--tolerance-n must be a finite number >= 0, got {args.tolerance_n}")
    cal = load_calibration(args.calibration)
    try:
        frames = read_log(args.log)
        result = replay(frames, make_params(cal), cal.timing.control_period_s, clock=args.clock,
                        log_name=str(args.log))  # fmt: skip
    except (ReplayError, SilError, ValueError) as exc:
        raise CliError(str(exc)) from None
    with results_dir(args, "replay", [cal.source]) as rd:  # claimed after every check: a bad LOG leaves no folder
        report = {**result.as_dict(), "calibration": cal.source, "clock": args.clock, "tolerance_n": args.tolerance_n}
        write_json_atomic(rd.path / "replay.json", json_clean(report), indent=1)
    print(f"{args.log}: {result.input_frames} frames into the ECU ({cal.source})")
    print(f"{'message':<12} {'recorded':>9} {'replayed':>9} {'differ':>7}")
    for name in sorted(set(result.recorded) | set(result.replayed)):
        print(f"{name:<12} {result.recorded.get(name, 0):>9} {result.replayed.get(name, 0):>9} "
              f"{result.mismatched.get(name, 0):>7}")  # fmt: skip
    counts_equal = result.recorded == result.replayed
    only_forces = set(result.mismatched) <= {"ActuatorCmd"} and counts_equal
    accepted = result.identical or (only_forces and result.max_force_difference_n <= args.tolerance_n)
    if result.identical:
        print("identical: the ECU sends every recorded frame, bit for bit")
    else:
        print(f"largest ActuatorCmd force difference {result.max_force_difference_n:g} N; first difference: "
              f"{result.first_mismatch}")  # fmt: skip
    print(f"wrote {args.out / 'replay.json'}")
    if not accepted:
        print(f"frac: replay differs from the log (tolerance {args.tolerance_n:g} N)", file=sys.stderr)
        return 1
    return 0
