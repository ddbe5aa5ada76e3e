"""HIL speed: control cycles per second in lockstep, and real-time response figures.

Run on any machine (python-can virtual bus, in-process ECU):

    .venv/bin/python benchmarks/bench_hil.py [--cycles 3000] [--json FILE]

and on a real vcan0 (frac-ecu process), e.g. inside the test VM:

    tests/hil/run-vcan.sh --fd -- python benchmarks/bench_hil.py --vcan --json "$FRAC_VCAN_RESULTS/bench.json"

Figures: lockstep cycles/s over each bus with the bus log on and off, SIL steps/s of the same
scenario in the same process (``simulate(cal, "frac-fixed", ...)``) and the ratio HIL/SIL; real-time
runs at the given time scales: cycle latency (sensor frames sent -> ActuatorCmd received; median,
p99, max), wake-up lateness against the absolute deadline and true jitter (interval - period) as
separate figures, deadline misses, and the verdict against issue 17's target. Prints measured
numbers only; the first run of each kind is a warm-up (JIT, library load).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path
from typing import Any

from frac.calibration import Calibration, load_calibration
from frac.hil import HilConfig, run_hil
from frac.road import make_road
from frac.simulate import simulate

#: issue 17, on an idle 2-core machine over 60 s (--rt-cycles 60000)
TARGET_P99_MS = 0.25
TARGET_MISSED = 0.001


def _road(cal: Calibration) -> Any:
    return make_road("ramp", cal.vehicle, start_m=2.0)


def sil_rate(cal: Calibration, cycles: int) -> float:
    period = cal.timing.control_period_s
    simulate(cal, "frac-fixed", _road(cal), 20 * period)
    t0 = time.perf_counter()
    simulate(cal, "frac-fixed", _road(cal), cycles * period)
    return cycles / (time.perf_counter() - t0)


def hil_rate(cal: Calibration, interface: str, cycles: int, log: bool) -> float:
    period = cal.timing.control_period_s
    with tempfile.TemporaryDirectory() as tmp:
        cfg = HilConfig(road=_road(cal), duration_s=20 * period, interface=interface,
                        log_path=Path(tmp) / "bus" if log else None)  # fmt: skip
        run_hil(cal, cfg)
        cfg.duration_s = cycles * period
        result = run_hil(cal, cfg)
    return cycles / result.timings_s["run_s"]


def realtime(cal: Calibration, interface: str, cycles: int, scale: float) -> dict[str, Any]:
    cfg = HilConfig(road=_road(cal), duration_s=cycles * cal.timing.control_period_s, interface=interface,
                    timing="realtime", time_scale=scale, response_timeout_s=10.0)  # fmt: skip
    report = run_hil(cal, cfg).realtime
    assert report is not None
    return report.as_dict()


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--cycles", type=int, default=3000, help="control cycles per lockstep run")
    ap.add_argument("--rt-cycles", type=int, default=2000, help="control cycles per real-time run")
    ap.add_argument("--scales", default="1,0.5", help="real-time time scales, comma-separated")
    ap.add_argument("--vcan", action="store_true", help="also over socketcan vcan0 against frac-ecu")
    ap.add_argument("--json", type=Path, help="append the figures as one JSON line to this file")
    args = ap.parse_args()
    cal = load_calibration()
    where = os.environ.get("FRAC_VCAN_PATH", "no vcan runner")
    print(f"HIL benchmark: {platform.node()} kernel {platform.release()}, {where}, {args.cycles} lockstep cycles")
    doc: dict[str, Any] = {"kernel": platform.release(), "vcan_path": where, "cycles": args.cycles}
    sil = sil_rate(cal, args.cycles)
    doc["sil_steps_per_s"] = sil
    print(f"{'SIL frac-fixed (simulate)':42s} {sil:10.0f} steps/s")
    interfaces = ["virtual", *(["socketcan"] if args.vcan else [])]
    for interface in interfaces:
        for log in (False, True):
            rate = hil_rate(cal, interface, args.cycles, log)
            key = f"lockstep_{interface}{'_log' if log else ''}"
            doc[key] = rate
            label = f"lockstep {interface}{' + candump log' if log else ''}"
            print(f"{label:42s} {rate:10.0f} cycles/s   ({rate / sil:.3f} x SIL)")
    for interface in interfaces:
        for scale in (float(s) for s in args.scales.split(",")):
            r = realtime(cal, interface, args.rt_cycles, scale)
            doc[f"realtime_{interface}_x{scale:g}"] = r
            lat, jit, late = r["latency"], r["jitter"], r["lateness"]
            lat_text = (f"cycle latency median {lat['median_ms']:.3f} p99 {lat['p99_ms']:.3f} max {lat['max_ms']:.3f} "
                        "ms" if lat else "no answer in time")  # fmt: skip
            misses = r["deadline_misses"] / max(1, r["cycles"])
            ok = lat is not None and lat["p99_ms"] <= TARGET_P99_MS and misses <= TARGET_MISSED
            print(f"real time {interface} x{scale:g} ({1000 * scale:.0f} Hz wall): {lat_text}; lateness p99 "
                  f"{late['p99_ms']:.3f} max {late['max_ms']:.3f} ms; jitter median {jit['median_ms']:.3f} p99 "
                  f"{jit['p99_ms']:.3f} max {jit['max_ms']:.3f} ms; deadline misses {r['deadline_misses']}/"
                  f"{r['cycles']} ({100 * misses:.2f} %), overruns {r['overruns']}; target p99 <= "
                  f"{TARGET_P99_MS} ms, <= {100 * TARGET_MISSED:g} % misses: {'PASS' if ok else 'FAIL'}")  # fmt: skip
    if args.json is not None:
        with args.json.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(doc) + "\n")


if __name__ == "__main__":
    main()
