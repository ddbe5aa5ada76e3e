"""The frac command: outputs it promises, and one-line errors (exit 2, no traceback) for bad input."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from frac.cli import main
from frac.controllers import PassiveController


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "frac.cli", *args], capture_output=True, text=True, timeout=300)


def test_simulate_writes_metrics_time_series_and_plots(tmp_path: Path, capsys):
    out = tmp_path / "sim"
    rc = main(["simulate", "--controller", "passive,frac", "--duration", "1.5", "--out", str(out), "--quiet"])
    assert rc == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["controllers"]) == {"passive", "frac"}
    assert doc["controllers"]["passive"]["force_peak_n_max"] == 0.0
    with np.load(out / "timeseries_frac.npz") as ts:
        assert ts["bounce_m"].shape == (1500, 1) and ts["force_applied_n"].shape == (1500, 1, 4)
    for png, size_in in (("body.png", (11, 8.5)), ("deflection.png", (11, 6.5)), ("force.png", (11, 6.5)),
                         ("tyre_load.png", (11, 6.5))):  # fmt: skip
        pixels = matplotlib.image.imread(out / png)  # a PNG of the figure's size at 110 dpi
        assert pixels.shape[:2] == (round(size_in[1] * 110), round(size_in[0] * 110)), png
    table = capsys.readouterr().out
    assert "bounce_acc_wk_rms_m_s2" in table and "%" in table


def test_simulate_csv_has_one_column_per_signal_and_corner(tmp_path: Path):
    out = tmp_path / "csv"
    assert main(["simulate", "--controller", "pid", "--duration", "0.2", "--format", "csv", "--no-plots",
                 "--out", str(out), "--quiet", "--road", "bump"]) == 0  # fmt: skip
    header = (out / "timeseries_pid.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "force_applied_n_RR" in header and "bounce_m" in header


@pytest.mark.parametrize(
    "args, message",
    [
        (["simulate", "--controller", "nope"], "unknown controller 'nope'"),
        (["simulate", "--road-option", "height_m"], "KEY=VALUE"),
        (["simulate", "--road-option", "colour=red"], "colour"),
        (["simulate", "--duration", "-1"], "duration"),
        (["simulate", "--friction-n", "1,2"], "1 or 4 values"),
        (["simulate", "--calibration", "/nonexistent.toml"], "not found"),
        (["frf", "--f-min", "5", "--f-max", "1"], "--f-min"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path: Path, args, message, capsys):
    """In this process (``frac.cli.main``, what the entry point calls); --help below runs the real command."""
    out = tmp_path / "o"
    rc = main([*args, "--out", str(out)] if args[0] in ("simulate", "frf") else args)
    stderr = capsys.readouterr().err
    assert rc == 2, stderr
    assert "Traceback" not in stderr
    err = [line for line in stderr.splitlines() if line.startswith("frac: error:")]
    assert len(err) == 1 and message in err[0], stderr
    assert not out.exists(), "a refused command writes nothing"


def test_broken_calibration_names_the_key(tmp_path: Path):
    from frac.calibration import DEFAULT_CALIBRATION_PATH

    bad = tmp_path / "bad.toml"
    bad.write_text(DEFAULT_CALIBRATION_PATH.read_text().replace("sprung_mass_kg = 1000.0", "sprung_mass_kg = -3"))
    proc = _run(["calibration", "--calibration", str(bad)])
    assert proc.returncode == 2 and "vehicle.sprung_mass_kg" in proc.stderr and "Traceback" not in proc.stderr


def test_results_of_finished_controllers_survive_a_later_failure(tmp_path: Path, monkeypatch):
    import frac.controllers as controllers

    class Exploding(PassiveController):
        def step(self, *a):
            raise controllers.ControllerError("ECU model exploded")

    monkeypatch.setitem(controllers._FACTORIES, "pid", lambda cal, n: Exploding(n))
    out = tmp_path / "partial"
    rc = main(["simulate", "--controller", "passive,pid", "--duration", "0.3", "--no-plots", "--out", str(out),
               "--quiet"])  # fmt: skip
    assert rc == 2
    doc = json.loads((out / "metrics.json").read_text())
    assert list(doc["controllers"]) == ["passive"]
    assert (out / "timeseries_passive.npz").exists()


def test_help_reads_like_a_manual():
    proc = _run(["simulate", "--help"])
    assert proc.returncode == 0
    for word in ("--controller", "--road", "--payload-kg", "metrics.json", "default:"):
        assert word in proc.stdout


def test_compare_reports_identical_runs_as_identical_and_fails_over_tolerance(tmp_path: Path, capsys):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    common = ["simulate", "--controller", "frac", "--duration", "1", "--no-plots", "--quiet"]
    assert main([*common, "--out", str(a)]) == 0
    assert main([*common, "--out", str(b)]) == 0
    assert main([*common, "--out", str(c), "--payload-kg", "300"]) == 0
    capsys.readouterr()
    assert main(["compare", str(a), str(b), "--tolerance", "0"]) == 0
    assert "max |difference| of force_applied_n over 1000 samples: 0" in capsys.readouterr().out
    assert main(["compare", str(a), str(c), "--tolerance", "0.001"]) == 1
    table = capsys.readouterr().out
    assert re.search(r"^deflection_rms_m_max +\S", table, re.M)  # RMS travel, worst corner, in the comparison
    doc = json.loads((c / "metrics.json").read_text())["controllers"]["frac"]
    assert {f"deflection_rms_m_{k}" for k in ("FL", "FR", "RL", "RR")} <= doc.keys()
    assert "gap_loss_corners" in doc  # the ramp (default road) settles


def test_deprecated_controller_name_runs_the_new_one_with_one_note(tmp_path: Path):
    old, new = tmp_path / "old", tmp_path / "new"
    common = ["simulate", "--duration", "0.3", "--road-option", "start_m=1", "--no-plots", "--quiet"]
    proc = _run([*common, "--controller", "frac-fixed-gains", "--out", str(old)])
    assert proc.returncode == 0, proc.stderr
    notes = [line for line in proc.stderr.splitlines() if line.startswith("frac: note:")]
    assert notes == ["frac: note: controller 'frac-fixed-gains' is now called 'frac-const-gains' "
                     "(the old name goes in the next release)"], proc.stderr  # fmt: skip
    assert main([*common, "--controller", "frac-const-gains", "--out", str(new)]) == 0
    assert list(json.loads((old / "metrics.json").read_text())["controllers"]) == ["frac-const-gains"]
    with np.load(old / "timeseries_frac-const-gains.npz") as a, np.load(new / "timeseries_frac-const-gains.npz") as b:
        assert np.array_equal(a["force_applied_n"], b["force_applied_n"])
        assert np.max(np.abs(a["force_applied_n"])) > 10.0


def test_calibration_with_a_renamed_key_names_the_new_key(tmp_path: Path):
    from frac.calibration import DEFAULT_CALIBRATION_PATH

    old = tmp_path / "old.toml"
    old.write_text(DEFAULT_CALIBRATION_PATH.read_text().replace("constant_kd_n_s_per_m", "fixed_kd_n_s_per_m"))
    proc = _run(["calibration", "--calibration", str(old)])
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith(f"frac: error: {old}: ")
    assert proc.stderr.strip().endswith("key 'frac.fixed_kd_n_s_per_m' is now called 'frac.constant_kd_n_s_per_m': "
                                        "rename it in the calibration")  # fmt: skip


def test_plots_show_every_controller_on_labelled_axes(calibration) -> None:
    from frac.report import BODY_ROWS, CORNER_FIGURES, body_figure, corner_figure
    from frac.road import make_road
    from frac.simulate import simulate

    road = make_road("bump", calibration.vehicle, start_m=1.0)
    results = [simulate(calibration, name, road, 0.4) for name in ("passive", "frac")]
    fig = body_figure(results)
    axes = fig.axes
    assert len(axes) == 6
    for i, (disp, ks, label, acc, ka, label_a) in enumerate(BODY_ROWS):
        for ax, signal, scale, ylabel in ((axes[2 * i], disp, ks, label), (axes[2 * i + 1], acc, ka, label_a)):
            assert ax.get_ylabel() == ylabel
            assert [line.get_label() for line in ax.get_lines()] == ["passive", "frac"]
            for line, r in zip(ax.get_lines(), results, strict=True):
                np.testing.assert_array_equal(line.get_xdata(), r.t_s)
                np.testing.assert_array_equal(line.get_ydata(), r.signals[signal][:, 0] * scale)
    assert axes[4].get_xlabel() == axes[5].get_xlabel() == "time (s)"
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["passive", "frac"]
    for signal, scale, ylabel, _title in CORNER_FIGURES.values():
        fig = corner_figure(results, signal, scale, ylabel)
        assert [ax.get_title() for ax in fig.axes] == ["FL", "FR", "RL", "RR"]
        for j, ax in enumerate(fig.axes):
            assert ax.get_ylabel() == ylabel and len(ax.get_lines()) == 2
            np.testing.assert_array_equal(ax.get_lines()[1].get_ydata(), results[1].signals[signal][:, 0, j] * scale)
    # the bump loads the actuators: the force figure is not a flat line
    force = corner_figure(results, *CORNER_FIGURES["force.png"][:3])
    assert np.max(np.abs(force.axes[0].get_lines()[1].get_ydata())) > 10.0
