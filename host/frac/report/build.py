"""``frac report`` from start to finish: run everything (:func:`collect`), draw and write (:func:`write_report`).

The frontier jobs go to a worker process first, the random-road runs next (each finished series
hands its distance-to-frontier job to the worker at once), then the ramp, the frequency responses
and the evidence; the frontier's results are collected last. Each stage's wall time is kept and
shown in the report.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

from frac.calibration import Calibration
from frac.frontier.budget import FrontierDistance
from frac.linear_model import LinearFullCar
from frac.report import claims as claims_mod
from frac.report.canvas import data_uri, figure_bytes, finish
from frac.report.config import ReportConfig, Series, series_for
from frac.report.data import ReportData
from frac.report.evidence import fam_table_error, fixed_vs_float, sil_vs_hil, target_figures
from frac.report.frf_plots import mode_markers
from frac.report.frontier_jobs import FrontierWork, distance, frontier_for, map_points
from frac.report.html import FigureRef, esc, page
from frac.report.output import OutputFolder
from frac.report.paper import software_version
from frac.report.runs import ProgressFactory, RandomRoadSummary, frequency_responses, ramp_runs, random_road_runs
from frac.report.sections import FIGURES, sections
from frac.results_dir import json_clean
from frac.road import make_road
from frac.simulate import simulate

Say = Callable[[str], None]


class _Stages:
    def __init__(self, say: Say) -> None:
        self.say = say
        self.times: dict[str, float] = {}
        self.t0 = time.perf_counter()

    def run(self, name: str, fn: Callable[[], Any]) -> Any:
        self.say(f"{name} ...")
        t = time.perf_counter()
        out = fn()
        self.times[name] = time.perf_counter() - t
        self.say(f"{name}: {self.times[name]:.1f} s")
        return out


class Pending:
    """The frontier jobs still running in the worker; :meth:`resolve` waits for them and fills the data."""

    def __init__(self, data: ReportData, points: dict[Any, Future[Any]], distances: dict[Any, Future[Any]]) -> None:
        self.data, self.points, self.distances = data, points, distances

    def resolve(self, stages: _Stages) -> None:
        def wait() -> None:
            self.data.map_points = {k: f.result() for k, f in self.points.items()}
            for (key, case), fut in self.distances.items():
                self.data.distances.setdefault(key, {})[case] = fut.result()

        stages.run("frontier (waiting for the worker)", wait)


def collect(
    cals: list[Calibration],
    names: list[str],
    cfg: ReportConfig,
    work: FrontierWork,
    stages: _Stages,
    progress: ProgressFactory,
) -> tuple[ReportData, Pending]:
    """Run every simulation of the report; the frontier jobs are handed to ``work`` and left pending."""
    baselines, floats, fixed = series_for(cals, names)
    data = ReportData(cfg, cals, names, baselines, floats, fixed)
    data.modes = mode_markers(LinearFullCar.from_calibration(cals[0]).modes())
    points = map_points(
        work, cals[0], cfg.road_cases, cfg.map_travel_scales, cfg.map_tyre_scales, cfg.map_cost, cfg.frontier_costs
    )
    pending: dict[tuple[str, str], Future[FrontierDistance]] = {}

    def done(s: Series, summary: dict[str, RandomRoadSummary]) -> None:
        data.random[s.key] = summary
        if s.key == "passive":
            return
        for case in cfg.road_cases:
            passive = data.random["passive"][case.key].measurement
            pending[(s.key, case.key)] = work.submit(
                distance, cals[0], case, summary[case.key].measurement, passive, cfg.frontier_costs
            )

    stages.run("random roads", lambda: random_road_runs(cals, data.compared, cfg, progress, on_done=done))
    data.ramp = stages.run("limited ramp", lambda: ramp_runs(cals, [*data.compared, *data.fixed], progress))
    data.frf = stages.run(
        "frequency responses",
        lambda: frequency_responses(
            cals, data.compared, cfg, progress, payload_keys=["passive", *(s.key for s in floats)]
        ),
    )
    stages.run("evidence", lambda: _evidence(data, progress))
    data.frontiers = {c.key: frontier_for(cals[0], c) for c in cfg.road_cases}
    return data, Pending(data, points, pending)


def _evidence(data: ReportData, progress: ProgressFactory) -> None:
    cfg, cals = data.cfg, data.cals
    for s, fx in zip(data.floats, data.fixed, strict=True):
        out = [fixed_vs_float("limited ramp", data.ramp[s.key], data.ramp[fx.key])]
        case = cfg.road_cases[0]
        road = make_road(
            "iso8608", cals[s.calibration].vehicle, road_class=case.road_class, seed=0, speed_m_per_s=case.speed_m_per_s
        )
        runs = [
            simulate(cals[s.calibration], name, road, cfg.fixed_random_duration_s, record_diagnostics=False)
            for name in ("frac", "frac-fixed")
        ]
        out.append(fixed_vs_float(f"{case.label}, seed 0", *runs))
        data.fixed_vs_float[s.key] = out
        data.fam_error[s.key] = fam_table_error(cals[s.calibration])
    data.sil_vs_hil = sil_vs_hil(cals[0], make_road("ramp", cals[0].vehicle), cfg.hil_duration_s)
    data.target = target_figures()


# ---------------------------------------------------------------------------------------------- writing


#: figures drawn only once the frontier's results are in
NEEDS_FRONTIER = frozenset({"fig-map"})


def _render(
    data: ReportData, out: OutputFolder, anchors: frozenset[str] | None, skip: frozenset[str]
) -> dict[str, FigureRef]:
    refs = {}
    for spec in FIGURES:
        if spec.anchor in skip or (anchors is not None and spec.anchor not in anchors):
            continue
        fig = finish(spec.draw(data))
        png = figure_bytes(fig, "png")
        out.write_bytes(f"{spec.stem}.png", png)
        out.write_bytes(f"{spec.stem}.svg", figure_bytes(fig, "svg"))
        refs[spec.anchor] = FigureRef(
            spec.anchor, data_uri(png), spec.caption(data), (f"{spec.stem}.png", f"{spec.stem}.svg"), alt=spec.anchor
        )
    return refs


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def summary_json(data: ReportData, claim_rows: list[claims_mod.ClaimRow], wall_s: float) -> dict[str, Any]:
    """The machine-readable side of the page: claims, random-road figures, distances, evidence, timings."""
    return _clean(
        {
            "generator": "frac report",
            "software": software_version(),
            "configuration": data.cfg.as_dict(),
            "calibrations": [c.source for c in data.cals],
            "series": [s.label for s in (*data.compared, *data.fixed)],
            "claims": [
                {
                    "number": r.claim.number,
                    "quote": r.claim.quote,
                    "where": r.claim.where,
                    "criterion": r.claim.criterion,
                    "anchors": list(r.claim.anchors),
                    "outcomes": [
                        {"series": s, "verdict": o.verdict, "measured": o.measured}
                        for s, o in zip(
                            [x.label for x in data.floats] if r.claim.about_frac else ["baseline"],
                            r.outcomes,
                            strict=True,
                        )
                    ],
                }
                for r in claim_rows
            ],
            "random_roads": {
                case.key: {
                    s.label: data.random[s.key][case.key].measurement.as_dict()
                    | {"vdv_m_s175": data.random[s.key][case.key].vdv_m_s175}
                    for s in data.compared
                }
                for case in data.cfg.road_cases
            },
            "distances": {
                data.series(k).label: {c: d.as_dict() for c, d in v.items()} for k, v in data.distances.items()
            },
            "fixed_vs_float": {data.series(k).label: [e.__dict__ for e in v] for k, v in data.fixed_vs_float.items()},
            "sil_vs_hil": None if data.sil_vs_hil is None else data.sil_vs_hil.__dict__,
            "fam_table_error": {data.series(k).label: v for k, v in data.fam_error.items()},
            "target": data.target,
            "timings_s": data.timings_s,
            "wall_s": wall_s,
        }
    )


def build_report(
    cals: list[Calibration],
    names: list[str],
    cfg: ReportConfig,
    out: OutputFolder,
    say: Say,
    progress: ProgressFactory,
    started: float,
    command: str,
) -> ReportData:
    """Run, draw and write the whole report (index.html, figures, report.json) into ``out``."""
    stages = _Stages(say)
    with FrontierWork(cfg.workers) as work:
        data, pending = collect(cals, names, cfg, work, stages, progress)
        refs = stages.run("figures", lambda: _render(data, out, None, NEEDS_FRONTIER))  # while the worker finishes
        pending.resolve(stages)
    refs |= stages.run("frontier figure", lambda: _render(data, out, NEEDS_FRONTIER, frozenset()))
    refs = {spec.anchor: refs[spec.anchor] for spec in FIGURES}
    claim_rows = claims_mod.evaluate(data)
    data.timings_s = stages.times
    wall = time.perf_counter() - started
    data.timings_s["total"] = wall
    ver = software_version()
    counts = {
        v: sum(o.verdict == v for r in claim_rows for o in r.outcomes)
        for v in (claims_mod.HOLDS, claims_mod.PARTLY, claims_mod.FAILS)
    }
    header = (
        f"<h1>FRAC validation report</h1><p>calibration(s) {esc(', '.join(data.names))} · configuration "
        f"<b>{esc(data.cfg.name)}</b> · frac {esc(ver['frac'])}, commit {esc(ver['commit'])} · generated "
        f"{esc(time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()))} in {wall:.0f} s</p>"
        f"<p>The paper's claims: {counts[claims_mod.HOLDS]} hold, {counts[claims_mod.PARTLY]} partly, "
        f'{counts[claims_mod.FAILS]} do not hold (<a href="#claims" style="color:#fff">section 7</a>)</p>'
        f"<p><code>{esc(command)}</code></p>"
    )
    doc = page("FRAC validation report", header, sections(data, refs, claim_rows))
    out.write_text("index.html", doc)
    summary = json_clean(summary_json(data, claim_rows, wall))
    out.write_text("report.json", json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return data
