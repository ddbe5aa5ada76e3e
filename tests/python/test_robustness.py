"""``frac robustness``: the harness's contract, the physics it must show, and the ablation mapping.

Short runs (1 seed, 2 s of ISO road, the ramp at its own length, two law variants): the contract
and the signs of the effects, not the figures of docs/robustness.md.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from frac.calibration import CalibrationError
from frac.cli import main
from frac.road import make_road
from frac.robustness import (
    FIGURES,
    LAW_VARIANTS,
    LIMIT_PERCENT,
    NO_ADAPTIVE,
    NO_ROBUST,
    PLANT_CASES,
    calibration_with_overrides,
    markdown_table,
    run_robustness,
    write_outputs,
)
from frac.simulate import simulate

LAWS = ("full", "passive", "nominal-only")  # the order run_robustness gives: full first, then as asked
ROADS = ("ramp", "iso8608-C")


CHECKPOINTS: list[dict] = []


@pytest.fixture(scope="module")
def doc() -> dict:
    return run_robustness(seeds=1, duration_s=2.0, laws=("passive", "nominal-only", "full"),
                          checkpoint=lambda d: CHECKPOINTS.append(json.loads(json.dumps(d))))  # fmt: skip


def test_every_law_road_and_plant_case_is_reported_with_finite_figures(doc: dict) -> None:
    # 'full' runs first whatever the order asked (the ablations are compared with it); one checkpoint per law
    assert [list(c["results"]) for c in CHECKPOINTS] == [["full"], ["full", "passive"], list(LAWS)]
    assert [c["complete"] for c in CHECKPOINTS] == [False, False, True] and doc["complete"] is True
    assert doc["plant_cases"].keys() == {c.key for c in PLANT_CASES}
    assert {"nominal", "friction-100n", "mass+30", "mass-30", "damper-fl-50"} <= doc["plant_cases"].keys()
    assert tuple(doc["results"]) == LAWS
    for law in LAWS:
        assert tuple(doc["results"][law]) == ROADS
        for road in ROADS:
            by_case = doc["results"][law][road]
            assert tuple(by_case) == tuple(c.key for c in PLANT_CASES)
            for entry in by_case.values():
                assert entry["figures"].keys() == FIGURES.keys()
                assert all(math.isfinite(v) and v > 0 for v in entry["figures"].values())
            assert all(v == 0.0 for v in by_case["nominal"]["change_vs_nominal_percent"].values())
    assert doc["law_variants"]["nominal-only"]["overrides"] == {**NO_ROBUST, **NO_ADAPTIVE}


def test_the_imperfections_move_the_figures_the_way_physics_says(doc: dict) -> None:
    full = doc["results"]["full"]

    def fig(road: str, case: str, key: str) -> float:
        return float(full[road][case]["figures"][key])

    # dry friction couples the body to the road: the ramp is felt more (measured +9 % with the default,
    # +31 % with the paper's law, which cancels the damper and so leaves the friction alone in the path)
    assert fig("ramp", "friction-100n", "heave_acc_rms_m_s2") > 1.05 * fig("ramp", "nominal", "heave_acc_rms_m_s2")
    # the same road forces on a lighter body accelerate it more (measured -22 % / +40 % on ISO C)
    iso = "iso8608-C"
    assert fig(iso, "mass+30", "heave_acc_rms_m_s2") < fig(iso, "nominal", "heave_acc_rms_m_s2")
    assert fig(iso, "mass-30", "heave_acc_rms_m_s2") > 1.1 * fig(iso, "nominal", "heave_acc_rms_m_s2")
    # a weak damper lets its wheel travel further (measured +16 % on ISO C)
    assert fig(iso, "damper-fl-50", "travel_rms_m") > 1.05 * fig(iso, "nominal", "travel_rms_m")
    # the whole law against none: passive feels the ramp far more (the target: >= 50 % less with FRAC)
    passive = doc["results"]["passive"]["ramp"]["nominal"]["change_vs_full_law_percent"]
    assert passive["heave_acc_rms_m_s2"] > 50.0


def test_changes_and_flags_are_computed_against_the_right_reference(doc: dict, tmp_path: Path) -> None:
    res = doc["results"]
    for law in LAWS:
        for road in ROADS:
            nominal = res[law][road]["nominal"]["figures"]
            for case, entry in res[law][road].items():
                for key, change in entry["change_vs_nominal_percent"].items():
                    assert change == pytest.approx(100 * (entry["figures"][key] / nominal[key] - 1), abs=1e-9)
                if law != "full":
                    full = res["full"][road][case]["figures"]
                    for key, change in entry["change_vs_full_law_percent"].items():
                        assert change == pytest.approx(100 * (entry["figures"][key] / full[key] - 1), abs=1e-9)
    worst = max(abs(c) for by_case in res["full"].values() for e in by_case.values()
                for c in e["change_vs_nominal_percent"].values())  # fmt: skip
    assert doc["within_limit"]["full"] == (worst <= LIMIT_PERCENT)
    table = markdown_table(doc)
    cells = re.findall(r"\(([+-][0-9.]+) %\)( \*\*!\*\*)?", table)
    assert cells and all((abs(float(v)) > LIMIT_PERCENT) == bool(flag) for v, flag in cells)
    assert table.count("| full | friction-100n |") == len(ROADS)
    j, md = write_outputs(doc, tmp_path)
    assert j.read_text().count('"change_vs_nominal_percent"') == len(LAWS) * len(ROADS) * len(PLANT_CASES)
    assert "| nominal-only | damper-fl-50 |" in md.read_text()


@pytest.mark.parametrize("law", ["no-robust", "no-adaptive", "nominal-only"])
def test_ablation_overrides_zero_exactly_the_term_they_name(calibration, law: str) -> None:
    road = make_road("iso8608", calibration.vehicle, road_class="D", seed=1)
    full = simulate(calibration, "frac", road, 2.0, record=("deflection_m",)).signals
    cut = simulate(calibration_with_overrides(None, LAW_VARIANTS[law]), "frac", road, 2.0,
                   record=("deflection_m",)).signals  # fmt: skip
    # the full law uses both terms on this road, so a zero below is the override's doing
    assert np.max(np.abs(full["ctrl_rho_d_n"])) > 0.0 and np.max(full["ctrl_rho_hat"]) > 0.0
    robust_off, adaptive_off = law in ("no-robust", "nominal-only"), law in ("no-adaptive", "nominal-only")
    assert np.all(cut["ctrl_rho_d_n"] == 0.0) == robust_off  # u_d = rho_d sat(sigma/eps_d) = 0
    assert np.all(cut["ctrl_rho_hat"] == 0.0) == adaptive_off  # u_p = rho_hat |Y_r| sat(...) = 0


def test_an_override_of_a_missing_key_is_an_error_not_a_no_op() -> None:
    with pytest.raises(CalibrationError, match=r"frac\.B2"):
        calibration_with_overrides(None, {"frac.B2": 0.0})


def test_cli_rejects_bad_options_in_one_line_before_touching_the_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = ["--out", str(tmp_path / "r")]
    assert main(["robustness", "--laws", "no-robust", *out]) == 2
    assert main(["robustness", "--seeds", "0", *out]) == 2
    assert main(["robustness", "--duration", "1e9", "--max-hours", "1", *out]) == 2  # the resource estimate
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("frac: error: ") for line in err), err
    assert "limit" in err[2]
    assert not (tmp_path / "r").exists()


def test_cli_run_writes_a_complete_results_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    argv = ["robustness", "--seeds", "1", "--duration", "0.5", "--laws", "full", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    assert "| full | mass-30 |" in capsys.readouterr().out
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "complete" and run["command"] == "robustness"
    assert {f["name"] for f in run["files"]} == {"robustness.json", "robustness.md"}
    assert json.loads((out / "robustness.json").read_text())["complete"] is True
    assert main(["robustness", "--laws", "full", "--out", str(out)]) == 2  # one folder, one run
