"""``frac tune``: the linear evaluator against ``frac simulate``, the calibration file it writes, and the command.

The evaluator's claim (docs/tuning.md §2) is that the linearised closed loop predicts what the
real law does. Two checks, on passive and on a constant-gains FRAC calibration with a damping
split (so every state of the linear law is exercised):

* same road, same seconds: the evaluator's closed loop driven by the very road heights of a
  ``frac simulate`` run gives the same RMS figures (this isolates the linearisation: delay, frozen
  gains, filters — no sampling error);
* the frequency-domain figures (ratios to passive) against a short ``frac simulate`` run of each,
  and the deterministic limited ramp.

The command: a tiny search (``--maxiter 1 --popsize 2``) writes a calibration that differs from
the base only in the tuned keys and whose figures are the ones reported; the same command gives the
same file; fixing every parameter at the paper's values reproduces comfort.toml's law; bad options
fail in one line with nothing written.
"""

from __future__ import annotations

import dataclasses
import json
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from frac.calibration import DEFAULT_CALIBRATION_PATH, Calibration, load_calibration
from frac.cli import main
from frac.controllers.frac_law import FracController
from frac.frontier.measure import RoadCase
from frac.frontier.model import full_car
from frac.plant import Imperfections
from frac.road import make_road
from frac.simulate import simulate
from frac.tune.calfile import checked_calibration, rewrite, tuned_keys
from frac.tune.closed_loop import LinearCar, closed_loop, time_response
from frac.tune.errors import TuneError
from frac.tune.linear_law import car_law, corner_law, passive_law
from frac.tune.params import LawPoint, point_of_calibration, search_space
from frac.tune.problem import Constraints, Problem
from frac.tune.verify import verify

C20 = RoadCase("C", 20.0)
#: a law away from the paper's: softer K0, split at 6 Hz with less damping below and more above
SPLIT = LawPoint(tau0=0.4, lam=5.0, kd=800.0, k0_share=0.8, c0_share=0.6, c0_hi=1.1, split_hz=6.0)


@pytest.fixture(scope="module")
def split_cal(calibration: Calibration) -> Calibration:
    """The default calibration with :data:`SPLIT` written by the tuner's own file writer."""
    text = Path(calibration.source).read_text(encoding="utf-8")
    keys = tuned_keys(SPLIT, calibration)
    return checked_calibration(rewrite(text, keys), keys, "split.toml")


@pytest.fixture(scope="module")
def car(calibration: Calibration) -> LinearCar:
    return LinearCar(calibration, 0.0, [C20])


def _rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=0))


@pytest.mark.parametrize("which", ["passive", "constant-gains"])
def test_linear_closed_loop_reproduces_simulate_on_the_same_road(which: str, split_cal: Calibration,
                                                                  car: LinearCar) -> None:  # fmt: skip
    road = make_road("iso8608", split_cal.vehicle, road_class="C", seed=3, speed_m_per_s=20.0)
    duration = 6.0
    if which == "passive":
        law, ctrl = passive_law(), "passive"
    else:
        law = car_law(point_of_calibration(split_cal, "constant-gains"), split_cal)
        ctrl = FracController(split_cal, 1, mode="constant-gains")
    run = simulate(split_cal, ctrl, road, duration, record_diagnostics=False)
    t = run.t_s
    m = car.model
    y = time_response(closed_loop(m, car.measurements, law, car.period_s), slice(None), road.heights(t), t[1] - t[0])
    s = run.signals
    tol = 0.001 if which == "passive" else 0.003  # measured: 0.02 % and 0.02 % (u_d, u_p left out: 0.02 %)
    np.testing.assert_allclose(_rms(y[:, 0]), _rms(s["bounce_acc_m_s2"][:, 0]), rtol=tol)
    np.testing.assert_allclose(_rms(y[:, m.rows("tyre")]), _rms(s["dynamic_tyre_force_n"][:, 0]), rtol=tol)
    np.testing.assert_allclose(_rms(y[:, m.rows("travel")]), _rms(s["deflection_m"][:, 0]), rtol=tol)
    if which != "passive":
        np.testing.assert_allclose(_rms(y[:, m.rows("force")]), _rms(s["force_applied_n"][:, 0]), rtol=0.01)


def test_linear_figures_agree_with_a_short_simulation(split_cal: Calibration) -> None:
    """Frequency-domain ratios to passive vs 20 s of simulate (one seed, same seed for both): heave and Wk
    within 4 %, tyre load within 8 % per corner (a 20 s record's sampling error), the ramp within 2 %."""
    problem = Problem(split_cal, [0.0], [C20], Constraints())
    lin = problem.evaluate(point_of_calibration(split_cal, "constant-gains")).cars["nominal"]
    td = verify(split_cal, [0.0], [C20], duration_s=20.0, seeds=(0,), mode="constant-gains").ratios("nominal")
    assert lin.acc["C20"] == pytest.approx(td["heave_acc_rms"]["C20"], rel=0.04)  # type: ignore[index]
    assert lin.wk["C20"] == pytest.approx(td["heave_acc_wk_rms"]["C20"], rel=0.04)  # type: ignore[index]
    np.testing.assert_allclose(lin.tyre["C20"], td["tyre_load_rms"]["C20"], rtol=0.08)  # type: ignore[index]
    assert lin.ramp_acc == pytest.approx(td["ramp_acc_rms"], rel=0.02)
    # and the law changes the figures enough for the comparison to mean something
    assert abs(lin.acc["C20"] - 1.0) > 0.1 and abs(lin.ramp_acc - 1.0) > 0.2


def test_linear_law_without_split_is_the_split_law_with_equal_dampings(calibration: Calibration) -> None:
    v = calibration.vehicle
    a = corner_law(LawPoint(0.3, 7.5, 1200.0, 1.0, 1.0, 1.0, 0.0), v.stiffness_n_per_m[0], v.damping_n_s_per_m[0],
                   290.9)  # fmt: skip
    b = corner_law(LawPoint(0.3, 7.5, 1200.0, 1.0, 1.0, 1.0, 8.0), v.stiffness_n_per_m[0], v.damping_n_s_per_m[0],
                   290.9)  # fmt: skip
    s = 2j * np.pi * np.array([0.5, 3.0, 12.0])

    def frf(law: object) -> np.ndarray:
        assert hasattr(law, "a")
        n = law.a.shape[0]  # type: ignore[attr-defined]
        x = np.linalg.solve(s[:, None, None] * np.eye(n) - law.a, np.broadcast_to(law.b, (3, *law.b.shape)))  # type: ignore[attr-defined]
        return np.asarray(law.c @ x + law.d)  # type: ignore[attr-defined]

    np.testing.assert_allclose(frf(a), frf(b), rtol=1e-12, atol=1e-9)
    assert b.n_states == a.n_states + 1


def test_laden_car_divides_tyre_load_by_the_laden_static_load(calibration: Calibration) -> None:
    v = calibration.vehicle
    laden = full_car(calibration, Imperfections(payload_kg=300.0))
    total = (v.sprung_mass_kg + 300.0 + sum(v.unsprung_mass_kg)) * v.gravity_m_per_s2
    assert laden.static_tyre_load_n.sum() == pytest.approx(total, rel=1e-12)
    assert laden.sprung_mass_kg == pytest.approx(1300.0)
    np.testing.assert_allclose(full_car(calibration).static_tyre_load_n, v.static_tyre_load_n(), rtol=1e-12)


def test_rewrite_keeps_comments_and_multiline_arrays_and_adds_missing_keys(calibration: Calibration) -> None:
    text = Path(calibration.source).read_text(encoding="utf-8")
    # an older-style file: a multi-line array and no split keys
    lines = [ln for ln in text.splitlines() if not ln.startswith(("nominal_damping_above_split", "damping_split_hz"))]
    old = re.sub(r"(?m)^nominal_stiffness_n_per_m = .*$",
                 "nominal_stiffness_n_per_m = [  # K0\n  16000.0, 16000.0,\n  20000.0, 20000.0,\n]", "\n".join(lines))
    assert "  20000.0, 20000.0,\n]" in old
    keys = tuned_keys(SPLIT, calibration)
    new = rewrite(old, keys)
    cal = checked_calibration(new, keys, "x.toml")
    assert cal.frac.damping_split_hz == 6.0
    assert cal.frac.nominal_stiffness_n_per_m == (12800.0, 12800.0, 16000.0, 16000.0)
    line = next(ln for ln in new.splitlines() if ln.startswith("SF2_lambda"))
    before = next(ln for ln in old.splitlines() if ln.startswith("SF2_lambda"))
    assert line.startswith("SF2_lambda = 0.0333333 ") and line.index("#") == before.index("#")  # comment kept in place
    assert "tau0, eq. 36" in new and "Appendix C" in new
    # every key outside the tuned ones reads back as in the base
    a, b = tomllib.loads(old), tomllib.loads(new)
    for table in ("vehicle", "actuator", "timing", "sensors", "flc", "pid"):
        assert a[table] == b[table]
    tuned = {k for (t, k) in keys.values if t == "frac"}
    assert {k: v for k, v in a["frac"].items() if k not in tuned | {"schedule"}} == {
        k: v for k, v in b["frac"].items() if k not in tuned | {"schedule"}}


@pytest.mark.parametrize(("fix", "bounds", "message"), [
    (["nope=1"], [], "unknown parameter 'nope'"),
    (["tau0=0"], [], "tau0 must be > 0"),
    (["tau0"], [], "NAME=VALUE"),
    ([], ["tau0=2:1"], "LOWER < UPPER"),
    (["tau0=0.3"], ["tau0=0.1:1"], "not free"),
])  # fmt: skip
def test_search_space_rejects_bad_options(fix: list[str], bounds: list[str], message: str) -> None:
    with pytest.raises(TuneError, match=message):
        search_space(LawPoint(0.3, 7.5, 1200.0, 1.0, 1.0, 1.0, 0.0), None, fix, bounds)


def test_no_split_drops_c0_share() -> None:
    space = search_space(LawPoint(0.3, 7.5, 1200.0, 1.0, 1.0, 1.0, 0.0), None, ["split_hz=0"], [])
    assert "c0_share" not in space.free and "split_hz" not in space.free
    assert space.point([0.5] * len(space.free)).c0_share == 0.5  # = c0_hi


def _frac(*args: str) -> int:
    """``frac ARGS`` in this process (the command's own error handling included)."""
    return main(list(args))


TINY = ("tune", "--maxiter", "1", "--popsize", "2", "--road-class", "C", "--speed", "20", "--payload-kg", "0,300",
        "--grid-points", "101", "--no-frontier", "--quiet", "--polish-iterations", "2")  # fmt: skip


def test_tune_command_writes_a_calibration_whose_figures_it_reports(tmp_path: Path, calibration: Calibration) -> None:
    out = tmp_path / "a"
    assert _frac(*TINY, "--verify-duration", "2", "--out", str(out)) in (0, 1)  # 1: nothing feasible in 28 trials
    doc = json.loads((out / "tune.json").read_text())
    run = json.loads((out / "run.json").read_text())
    assert doc["complete"] and run["status"] == "complete" and run["command"] == "tune"
    assert sorted(f["name"] for f in run["files"]) == ["tune.json", "tune_pareto.png", "tuned.toml"]
    assert all(f["sha256"] for f in run["files"])
    assert (out / "tune_pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["search_result"]["evaluations"] == len(doc["candidates"]) >= 14  # 2 x 7 initial + 1 generation
    tuned = load_calibration(out / "tuned.toml")
    base = tomllib.loads(Path(calibration.source).read_text(encoding="utf-8"))
    new = tomllib.loads((out / "tuned.toml").read_text(encoding="utf-8"))
    assert {k: v for k, v in base.items() if k != "frac"} == {k: v for k, v in new.items() if k != "frac"}
    changed = {k for k in new["frac"] if new["frac"][k] != base["frac"].get(k)} - {"schedule"}
    assert changed <= {"reference_time_constant_s", "nominal_stiffness_n_per_m", "nominal_damping_n_s_per_m",
                       "nominal_damping_above_split_n_s_per_m", "damping_split_hz", "constant_lambda_per_s",
                       "constant_kd_n_s_per_m"}  # fmt: skip
    assert {k for k in new["frac"]["schedule"] if new["frac"]["schedule"][k] != base["frac"]["schedule"][k]} <= {
        "SF2_lambda", "SF2_KD"}
    # the reported linear figures are those of the file as written
    problem = Problem(calibration, [0.0, 300.0], [C20], Constraints(), grid_points=101)
    again = problem.evaluate(point_of_calibration(tuned))
    assert doc["winner"]["linear"]["comfort"] == pytest.approx(again.comfort, rel=1e-9)
    assert set(doc["winner"]["time_domain"]["cars"]) == {"nominal", "+300 kg"}
    # the same command gives the same calibration (the header names the output folder, so it is skipped)
    assert _frac(*TINY, "--no-verify", "--no-plot", "--out", str(tmp_path / "b")) in (0, 1)
    body = [(p / "tuned.toml").read_text().splitlines()[2:] for p in (out, tmp_path / "b")]
    assert body[0] == body[1]


def test_fixing_every_parameter_at_the_papers_values_reproduces_comfort_toml(tmp_path: Path) -> None:
    """From default.toml every tuned key of comfort.toml; from comfort.toml itself its whole [frac] (the K_D sets,
    not tuned, are the one other difference between the two files)."""
    comfort = load_calibration("comfort")
    p = point_of_calibration(comfort)
    fixes = [f"--fix={k}={v!r}" for k, v in p.as_dict().items()]
    common = [*fixes, "--road-class", "C", "--speed", "20", "--payload-kg", "0", "--grid-points", "101", "--no-verify",
              "--no-plot", "--quiet", "--max-tyre-load", "off", "--max-travel", "off", "--max-tyre-peak", "off"]
    for base in ("default", "comfort"):
        out = tmp_path / base
        assert _frac("tune", *common, "--calibration", base, "--out", str(out)) in (0, 1)
        tuned = load_calibration(out / "tuned.toml")
        assert tuned.vehicle == comfort.vehicle
        if base == "comfort":
            assert tuned.frac == comfort.frac
        else:
            assert dataclasses.replace(tuned.frac, schedule=comfort.frac.schedule) == comfort.frac
            assert dataclasses.replace(tuned.frac.schedule, kd_sets=comfort.frac.schedule.kd_sets) == \
                comfort.frac.schedule


def test_fixing_every_parameter_at_the_defaults_values_reproduces_default_toml(tmp_path: Path) -> None:
    """The documented command of docs/tuning.md writes default.toml again, byte for byte below its provenance header."""
    fixes = ["tau0=0.63", "lambda=17.74", "kd=326.5", "k0_share=0", "c0_share=0.082", "c0_hi=0.787", "split_hz=24.25"]
    out = tmp_path / "default"
    args = [f"--fix={f}" for f in fixes]
    assert _frac("tune", *args, "--payload-kg", "0", "--grid-points", "101", "--no-verify", "--no-plot", "--quiet",
                 "--out", str(out)) in (0, 1)  # fmt: skip
    tuned = (out / "tuned.toml").read_text(encoding="utf-8").splitlines(keepends=True)
    assert tuned[0].startswith("# Tuned by `frac tune")
    body = "".join(tuned[next(i for i, line in enumerate(tuned) if line.startswith("# FRAC calibration")):])
    assert body == DEFAULT_CALIBRATION_PATH.read_text(encoding="utf-8")


@pytest.mark.parametrize("bad", [["--fix", "nope=1"], ["--bounds", "tau0=2:1"], ["--payload-kg", "x"],
                                 ["--max-travel", "-1"], ["--maxiter", "0"], ["--calibration", "missing.toml"]])
def test_bad_options_fail_in_one_line_and_write_nothing(tmp_path: Path, bad: list[str],
                                                        capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    out = tmp_path / "never"
    assert _frac("tune", *bad, "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert err.startswith("frac: error:") and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_ctrl_c_during_the_search_keeps_the_best_so_far(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from frac.tune import problem as problem_module

    evaluate = problem_module.Problem.evaluate
    calls = [0]

    def interrupted_once(self: Problem, point: LawPoint) -> object:
        calls[0] += 1
        if calls[0] == 11:  # Ctrl-C in the middle of the initial population
            raise KeyboardInterrupt
        return evaluate(self, point)

    monkeypatch.setattr(problem_module.Problem, "evaluate", interrupted_once)
    out = tmp_path / "i"
    assert _frac(*TINY, "--out", str(out)) == 130
    run = json.loads((out / "run.json").read_text())
    doc = json.loads((out / "tune.json").read_text())
    assert run["status"] == "interrupted" and doc["interrupted"] and not doc["complete"]
    assert len(doc["candidates"]) == 10
    assert {f["name"] for f in run["files"]} == {"tune.json", "tuned.toml"}
    load_calibration(out / "tuned.toml")
