"""frac montecarlo: study files, per-car draws, and identical tables on 1 and 2 Dask workers."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from frac.calibration import load_calibration
from frac.cli import main
from frac.montecarlo.engine import chunks, run_study
from frac.montecarlo.errors import MonteCarloError
from frac.montecarlo.sample import draw_car
from frac.montecarlo.spec import load_spec, parse_spec
from frac.plant import Imperfections, PlantParams

STUDY = """\
cars = 6
duration_s = 0.4
seed = 7
chunk_cars = 6
controllers = ["passive", "frac"]

[distributions]
sprung_mass_scale = {dist = "uniform", low = 0.8, high = 1.2}
damper_scale = {dist = "normal", mean = 1.0, std = 0.2, low = 0.5, high = 1.5}
coulomb_friction_n = {dist = "uniform", low = 0.0, high = 80.0}
speed_m_per_s = {dist = "uniform", low = 10.0, high = 30.0}
road_class = {dist = "choice", values = ["C", "D"]}
"""


def _spec(tmp_path: Path, text: str = STUDY):
    path = tmp_path / "study.toml"
    path.write_text(text, encoding="utf-8")
    return load_spec(path), path


def test_same_seeds_give_identical_tables_on_one_and_two_workers(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    spec, path = _spec(tmp_path)
    one = run_study(spec, workers=1)
    # two workers, other chunking, through the command (Parquet round trip)
    out = tmp_path / "mc"
    assert main(["montecarlo", str(path), "--workers", "2", "--chunk", "2", "--out", str(out), "--quiet"]) == 0
    two = pd.read_parquet(out / "montecarlo.parquet")
    assert len(chunks(dataclasses.replace(spec, chunk_cars=2))) == 6
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    assert list(one["controller"].unique()) == ["passive", "frac"]
    assert one["car"].tolist() == [0, 1, 2, 3, 4, 5] * 2
    # the cars really differ, and the active law does something on every one of them
    passive, frac = (one[one["controller"] == c].reset_index() for c in ("passive", "frac"))
    assert passive["sprung_mass_scale"].nunique() == 6
    assert (passive["force_peak_n_max"] == 0.0).all() and (frac["force_peak_n_max"] > 10.0).all()
    assert (frac["bounce_acc_wk_rms_m_s2"] != passive["bounce_acc_wk_rms_m_s2"]).all()
    for png in ("montecarlo_violin.png", "montecarlo_cdf.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "bounce_acc_wk_rms_m_s2" in capsys.readouterr().out


def test_a_car_draws_from_its_own_stream(tmp_path: Path) -> None:
    spec, _ = _spec(tmp_path)
    a, b = draw_car(spec, 3), draw_car(dataclasses.replace(spec, cars=1000, chunk_cars=1), 3)
    assert a == b
    assert draw_car(spec, 4) != a
    draws = [draw_car(dataclasses.replace(spec, cars=2000), i) for i in range(2000)]
    mass = np.array([d.values["sprung_mass_scale"] for d in draws])
    damper = np.array([d.values["damper_scale"] for d in draws])
    assert mass.min() >= 0.8 and mass.max() <= 1.2 and abs(mass.mean() - 1.0) < 0.01
    assert damper.min() >= 0.5 and damper.max() <= 1.5 and abs(np.median(damper) - 1.0) < 0.02
    classes = [d.values["road_class"] for d in draws]
    assert abs(classes.count("C") / 2000 - 0.5) < 0.05
    assert draws[0].values["spring_scale"] == (1.0, 1.0, 1.0, 1.0)  # not in the file: the fixed default


def test_sampled_scales_reach_the_plant() -> None:
    cal = load_calibration()
    nominal = PlantParams.from_calibration(cal)
    p = PlantParams.from_calibration(cal, Imperfections(sprung_mass_scale=1.1, pitch_inertia_scale=0.9,
                                                        roll_inertia_scale=1.2, tyre_stiffness_scale=0.8))  # fmt: skip
    assert p.sprung_mass_kg == pytest.approx(1.1 * nominal.sprung_mass_kg)
    assert p.pitch_inertia_kg_m2 == pytest.approx(0.9 * nominal.pitch_inertia_kg_m2)
    assert p.roll_inertia_kg_m2 == pytest.approx(1.2 * nominal.roll_inertia_kg_m2)
    assert p.tyre_stiffness_n_per_m == pytest.approx([0.8 * k for k in nominal.tyre_stiffness_n_per_m])
    assert PlantParams.from_calibration(cal, Imperfections()) == nominal


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"carz": 3}, "unknown key 'carz'"),
        ({"cars": 0}, "cars must be an integer >= 1"),
        ({"controllers": ["nope"]}, "unknown controller"),
        ({"distributions": {"mass": {"dist": "fixed", "value": 1}}}, "unknown parameter 'mass'"),
        ({"distributions": {"spring_scale": {"dist": "gauss"}}}, "dist ="),
        ({"distributions": {"spring_scale": {"dist": "uniform", "low": 1.0}}}, "needs high, low"),
        ({"distributions": {"spring_scale": {"dist": "uniform", "low": 1.0, "high": 0.5}}}, "low must be < high"),
        ({"distributions": {"spring_scale": {"dist": "normal", "mean": 1.0, "std": 0.2}}}, "clip with low"),
        ({"distributions": {"coulomb_friction_n": {"dist": "fixed", "value": -1.0}}}, ">= 0"),
        ({"distributions": {"road_class": {"dist": "choice", "values": ["Z"]}}}, "not an ISO 8608 class"),
        ({"distributions": {"road_class": {"dist": "uniform", "low": 1, "high": 2}}}, "road_class takes"),
    ],
)
def test_bad_study_files_are_one_line(doc: dict[str, object], message: str) -> None:
    with pytest.raises(MonteCarloError, match=message):
        parse_spec(doc)


def test_the_command_refuses_bad_input_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("cars = [", encoding="utf-8")
    assert main(["montecarlo", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("frac: error:") and "not valid TOML" in err and "\n" not in err
    assert main(["montecarlo", "--scheduler", "http://x", "--cars", "1", "--out", str(tmp_path / "o")]) == 2
    assert "tcp://HOST:PORT" in capsys.readouterr().err
    assert not (tmp_path / "o" / "montecarlo.parquet").exists()
    assert main(["montecarlo", "--cars", "4", "--max-memory-gb", "1e-6", "--out", str(tmp_path / "o")]) == 2
    assert "memory" in capsys.readouterr().err
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "mine.txt").write_text("keep", encoding="utf-8")
    full = str(tmp_path / "full")
    assert main(["montecarlo", "--cars", "1", "--duration", "0.1", "--workers", "1", "--out", full]) == 2
    assert "one folder holds one run" in capsys.readouterr().err
    assert (tmp_path / "full" / "mine.txt").read_text(encoding="utf-8") == "keep"
    assert main(["montecarlo", "--print-example"]) == 0
    assert parse_spec(__import__("tomllib").loads(capsys.readouterr().out)).cars == 256
