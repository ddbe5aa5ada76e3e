"""Issue 9 section 2: the road-holding table of docs/control-law.md section 6, measured.

Rows: passive, the default calibration, ``comfort.toml`` (the paper's law), the FLC and PID baselines,
and the centralised full-car LQR frontier at the default's own budget. Columns, per road (ISO 8608
class C at 20 m/s and D at 10 m/s, coherent tracks, 3 seeds x 60 s pooled): RMS heave acceleration
and its Wk-weighted value (change vs passive), worst-corner RMS dynamic tyre load and peak tyre unload
(ratio to passive), peak travel (ratio); then the heave sine dwell (1 Hz bounce gain, worst-corner
tyre-load peak near wheel hop, ratios) and the limited ramp (RMS heave acceleration change,
overshoot). Also the distance to the frontier in percentage points.

    .venv/bin/python benchmarks/bench_road_holding.py [--seeds 3] [--duration 60] [--json out.json]

Takes ~10 min on a quiet 2-core machine (most of it the frontier optimisation and 30 runs of 3 cars).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from frac.calibration import load_calibration
from frac.frf.closed_loop import road_holding_dwell
from frac.frontier.budget import Frontier, distance_to_frontier
from frac.frontier.lqr import HEAVE_COSTS
from frac.frontier.measure import STANDARD_CASES, measure, measure_passive
from frac.frontier.spectra import RoadSpectrum
from frac.road import make_road
from frac.simulate import simulate

RAMP_HEIGHT_M = 0.05


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--json", type=Path, default=None, help="also write the figures as JSON")
    args = parser.parse_args(argv)
    default, comfort = load_calibration("default"), load_calibration("comfort")
    rows = {"passive": (default, "passive"), "default": (default, "frac"), "comfort": (comfort, "frac"),
            "FLC": (default, "flc"), "PID": (default, "pid")}  # fmt: skip
    seeds = tuple(range(args.seeds))
    table: dict[str, dict[str, object]] = {name: {} for name in [*rows, "LQR frontier at default's budget"]}
    for case in STANDARD_CASES:
        print(f"[{case.label}] frontier and {len(rows)} controllers ...", file=sys.stderr, flush=True)
        passive = measure_passive(default, case, seeds=seeds, duration_s=args.duration)
        frontier = Frontier(default, RoadSpectrum.for_vehicle(default.vehicle, case.road_class, case.speed_m_per_s))
        for name, (cal, ctrl) in rows.items():
            m = passive if name == "passive" else measure(cal, ctrl, case, seeds=seeds, duration_s=args.duration,
                                                          label=name)  # fmt: skip
            d = distance_to_frontier(frontier, m, passive)
            table[name][case.key] = {
                "heave_pct": 100 * (m.heave_acc_rms_m_s2 / passive.heave_acc_rms_m_s2 - 1),
                "wk_pct": 100 * (m.heave_acc_wk_rms_m_s2 / passive.heave_acc_wk_rms_m_s2 - 1),
                "tyre_rms_ratio": (m.tyre_load_rms_ratio / passive.tyre_load_rms_ratio).tolist(),
                "unload_peak_ratio": (m.tyre_unload_peak_ratio / passive.tyre_unload_peak_ratio).tolist(),
                "travel_peak_ratio": float(np.max(m.travel_peak_m) / np.max(passive.travel_peak_m)),
                "distance_pp": d.distance_pp,
                "frontier_gain_pp": d.frontier_gain_pp,
            }
            if name == "default":
                table["LQR frontier at default's budget"][case.key] = {
                    "heave_pct": -d.frontier_gain_pp["unweighted"], "wk_pct": -d.frontier_gain_pp["wk"]}  # fmt: skip
    print("[dwell and ramp] ...", file=sys.stderr, flush=True)
    ref = road_holding_dwell(default, "passive")
    road = make_road("ramp", default.vehicle)
    ramp_p = simulate(default, "passive", road, road.default_duration_s).metrics()
    for name, (cal, ctrl) in rows.items():
        dw = road_holding_dwell(cal, ctrl)
        ramp = simulate(cal, ctrl, road, road.default_duration_s).metrics()
        table[name]["dwell"] = {
            "bounce_1hz_ratio": dw.bounce_1hz_m_per_m / ref.bounce_1hz_m_per_m,
            "tyre_peak_ratio": (dw.tyre_peak_n_per_m / ref.tyre_peak_n_per_m).tolist(),
        }
        table[name]["ramp"] = {
            "heave_pct": 100 * (ramp["bounce_acc_rms_m_s2"] / ramp_p["bounce_acc_rms_m_s2"] - 1),
            "overshoot_pct": 100 * (ramp["bounce_peak_m"] / RAMP_HEIGHT_M - 1),
            "gap_loss_corners": ramp["gap_loss_corners"],
        }
    _print(table)
    if args.json:
        args.json.write_text(json.dumps(table, indent=2) + "\n", encoding="utf-8")
    return 0


def _print(table: dict[str, dict[str, object]]) -> None:
    keys = [c.key for c in STANDARD_CASES]
    head = (
        "| | "
        + " | ".join(
            f"{k} heave | {k} Wk | {k} tyre RMS (worst) | {k} unload peak (worst) | {k} travel peak" for k in keys
        )
        + " | dwell 1 Hz | dwell tyre peak (worst) | ramp heave | ramp overshoot | frontier distance (pp, heave/Wk) |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for name, row in table.items():
        cells = []
        for k in keys:
            r = row.get(k, {})
            assert isinstance(r, dict)
            cells.append(f"{r['heave_pct']:+.1f} %")
            cells.append(f"{r['wk_pct']:+.1f} %")
            for key in ("tyre_rms_ratio", "unload_peak_ratio"):
                cells.append(f"{max(r[key]):.2f}" if key in r else "")
            cells.append(f"{r['travel_peak_ratio']:.2f}" if "travel_peak_ratio" in r else "")
        dwell, ramp = row.get("dwell"), row.get("ramp")
        if isinstance(dwell, dict) and isinstance(ramp, dict):
            cells += [f"{dwell['bounce_1hz_ratio']:.2f}", f"{max(dwell['tyre_peak_ratio']):.2f}",
                      f"{ramp['heave_pct']:+.1f} %", f"{ramp['overshoot_pct']:+.1f} %"]  # fmt: skip
        else:
            cells += ["", "", "", ""]
        dist = [row[k].get("distance_pp") for k in keys if isinstance(row.get(k), dict)]  # type: ignore[union-attr]
        cells.append(" ; ".join(f"{d[HEAVE_COSTS[0]]:.1f}/{d[HEAVE_COSTS[1]]:.1f}" for d in dist if d))
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    raise SystemExit(main())
