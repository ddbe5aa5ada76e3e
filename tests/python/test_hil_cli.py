"""``frac hil`` on the default virtual bus: result files, logs, comparison with SIL, one-line errors."""

from __future__ import annotations

import itertools
import json
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import matplotlib.image
import numpy as np
import pytest

from frac import FracDeprecationWarning, cli
from frac.codegen import REPO_ROOT
from frac.simulate import ALL_SIGNALS

pytestmark = pytest.mark.firmware
FRAC = [sys.executable, "-m", "frac.cli"]


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = cli.main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_default_run_writes_the_layout_of_frac_simulate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "hil"
    rc, stdout, _ = run_cli(["hil", "--duration", "0.7", "--out", str(out), "--quiet",
                             "--road-option", "start_m=2"], capsys)  # fmt: skip
    assert rc == 0 and "700 cycles: 700 ActuatorCmd, 70 status frames" in stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics["controllers"]) == ["frac-fixed"] and metrics["settings"]["ecu"] == "in-process"
    assert metrics["controllers"]["frac-fixed"]["force_peak_n_max"] > 100
    with np.load(out / "timeseries_frac-fixed.npz") as ts:
        assert set(ALL_SIGNALS) <= set(ts.files)
        assert ts["force_commanded_n"].shape == (700, 1, 4) and ts["ecu_corner_fault"].shape == (700, 1, 4)
        assert np.isnan(ts["ecu_mode"][:9]).all() and np.all(ts["ecu_mode"][9:] == 2)
    for png, (w_in, h_in) in (("body.png", (11, 8.5)), ("deflection.png", (11, 6.5)), ("force.png", (11, 6.5)),
                              ("tyre_load.png", (11, 6.5)), ("ecu_status.png", (11, 8))):  # fmt: skip
        assert matplotlib.image.imread(out / png).shape[:2] == (round(h_in * 110), round(w_in * 110)), png
    hil = json.loads((out / "hil.json").read_text())
    assert hil["harness"]["logged_frames"] == 700 * 6 + 70 * 3 == len((out / "bus.log").read_text().splitlines())


def test_frac_compare_sees_no_difference_to_the_sil_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    common = ["--duration", "0.6", "--quiet", "--no-plots", "--road-option", "start_m=2"]
    assert cli.main(["simulate", "--controller", "frac-fixed", "--out", str(tmp_path / "simulate"), *common]) == 0
    assert cli.main(["hil", "--out", str(tmp_path / "hil"), *common]) == 0
    capsys.readouterr()
    rc, stdout, _ = run_cli(["compare", str(tmp_path / "simulate"), str(tmp_path / "hil"), "--tolerance", "0"], capsys)
    assert rc == 0
    assert "max |difference| of force_applied_n over 600 samples: 0\n" in stdout
    assert "largest relative difference of a headline metric: 0 %" in stdout


def test_bus_log_is_read_by_cantools_and_can_utils(tmp_path: Path) -> None:
    out = tmp_path / "hil"
    assert cli.main(["hil", "--duration", "0.02", "--out", str(out), "--quiet", "--no-plots"]) == 0
    log = out / "bus.log"
    first = log.read_text().splitlines()[0]
    # wall-clock start + simulated time (a 1970 stamp made log2asc write a header per frame)
    assert re.fullmatch(r"\((\d{10})\.\d{6}\) vcan0 110##[0-9A-F]+ T", first), first
    assert abs(float(first[1:18]) - time.time()) < 600
    dec = subprocess.run([*FRAC[:1], "-m", "cantools", "decode", str(REPO_ROOT / "dbc/frac.dbc")],
                         stdin=log.open(), capture_output=True, text=True, check=True)  # fmt: skip
    assert dec.stdout.count("SensorFL(") == 20 and dec.stdout.count("ActuatorCmd(") == 20
    assert dec.stdout.count("EcuStatus(") == 2 and "Mode: FRAC_FUZZY" in dec.stdout
    if shutil.which("log2asc"):
        asc = subprocess.run(["log2asc", "-I", str(log), "vcan0"], capture_output=True, text=True, check=True)
        assert sum(" CANFD " in ln for ln in asc.stdout.splitlines()) == 20 * 6 + 2 * 3


@pytest.mark.parametrize(("fmt", "reader"), [("asc", can.ASCReader), ("blf", can.BLFReader)])
def test_asc_and_blf_logs_hold_every_frame(tmp_path: Path, fmt: str, reader: type) -> None:
    out = tmp_path / fmt
    assert cli.main(["hil", "--duration", "0.05", "--out", str(out), "--quiet", "--no-plots", "--log-format", fmt]) == 0
    frames = list(reader(str(out / f"bus.{fmt}")))
    assert len(frames) == 50 * 6 + 5 * 3  # 4 sensors, the TestClock, the command; status triples
    assert {m.arbitration_id for m in frames} == {0x100, 0x110, 0x111, 0x112, 0x113, 0x300, 0x301, 0x302, 0x7F0}


def test_csv_time_series(tmp_path: Path) -> None:
    out = tmp_path / "csv"
    assert cli.main(["hil", "--duration", "0.05", "--out", str(out), "--quiet", "--no-plots", "--format", "csv"]) == 0
    header = (out / "timeseries_frac-fixed.csv").read_text().splitlines()[0].split(",")
    assert "force_commanded_n_FL" in header and "ecu_rho_hat_RR" in header and len(header) > 60


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--interface", "socketcan", "--channel", "fracnone9"], "frac: error: "),
        (["--interface", "socketcan", "--ecu", "/no/ecu"], "frac: error: ECU binary /no/ecu not found"),
        (["--ecu", "/bin/true"], "frac: error: frac-ecu is a SocketCAN process: --ecu needs --interface socketcan"),
        (["--external-ecu", "--ecu", "/bin/true"], "frac: error: --ecu PATH starts frac-ecu; --external-ecu uses one"),
        (["--fault", "drop:corner=FL"], "frac: error: fault 'drop:corner=FL': needs a window"),
        (["--tester", "1.0:mode=sport"], "frac: error: tester mode 'sport': choose one of passive, constant-gains"),
        (["--timing", "realtime", "--time-scale", "0"], "frac: error: time scale must be > 0"),
        (["--fault", "ecu_kill:t=0.1", "--external-ecu"], "frac: error: fault ecu_kill needs an ECU the harness runs"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    rc, _, err = run_cli(["hil", "--duration", "0.01", "--quiet", "--out", str(tmp_path), *args], capsys)
    last = err.strip().splitlines()[-1]
    assert rc == 2 and last.startswith(message), err
    assert "Traceback" not in err


def test_help_names_every_fault_kind(capsys: pytest.CaptureFixture[str]) -> None:
    """--help is the manual: every kind the harness can inject (frac.hil.faults.FAULT_KINDS) is named in it."""
    from frac.hil.faults import FAULT_KINDS

    with pytest.raises(SystemExit) as exc:
        cli.main(["hil", "--help"])
    assert exc.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert [k for k in FAULT_KINDS if k not in text] == []


def test_missing_socketcan_names_the_fix(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = run_cli(["hil", "--interface", "socketcan", "--channel", "fracnone9", "--external-ecu", "--quiet",
                          "--out", str(tmp_path)], capsys)  # fmt: skip
    assert rc == 2
    assert ("no SocketCAN" in err and "run-vcan.sh" in err) or "no CAN interface 'fracnone9'" in err


def test_ecu_that_never_answers_keeps_the_log_and_partial_results(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc, _, err = run_cli(["hil", "--external-ecu", "--response-timeout", "0.2", "--quiet", "--out", str(tmp_path)],
                         capsys)  # fmt: skip
    assert rc == 2
    assert err.strip().splitlines()[-1] == ("frac: error: no answer from the ECU for cycle 0 (t = 0.000 s): no "
                                            "ActuatorCmd within 0.2 s; is an ECU running on vcan0?")  # fmt: skip
    hil = json.loads((tmp_path / "hil.json").read_text())
    assert hil["completed_cycles"] == 0 and hil["error"].startswith("no answer from the ECU for cycle 0")
    logged = len((tmp_path / "bus.log").read_text().splitlines())
    assert logged == 5, "cycle 0's sensor frames and its TestClock were logged"


def test_sigterm_keeps_the_cycles_done_and_exits_130(tmp_path: Path) -> None:
    proc = subprocess.Popen([*FRAC, "hil", "--duration", "60", "--quiet", "--no-plots", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 60

    def log_bytes() -> int:  # the log grows under its temporary name until the run ends (frac.results_dir)
        return sum(p.stat().st_size for p in tmp_path.glob(".frac-tmp-*-bus.log"))

    while log_bytes() < 100_000:
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.1)
    assert not (tmp_path / "bus.log").exists(), "a log is complete only under its own name"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines()[-1].startswith("frac: interrupted by SIGTERM")
    hil = json.loads((tmp_path / "hil.json").read_text())
    k = hil["completed_cycles"]
    assert 0 < k < 60_000 and hil["error"] == "interrupted"
    with np.load(tmp_path / "timeseries_frac-fixed.npz") as ts:
        assert ts["t_s"].shape == (k,)
    logged = (tmp_path / "bus.log").read_text().splitlines()
    assert len(logged) >= 5 * k, "the log was flushed"
    run = json.loads((tmp_path / "run.json").read_text())
    assert (run["status"], run["reason"]) == ("interrupted", "SIGTERM")
    assert {f["name"] for f in run["files"]} == {"bus.log", "timeseries_frac-fixed.npz", "metrics.json", "hil.json"}
    assert not list(tmp_path.glob(".frac-tmp-*")), "no temporary file is left"


def test_realtime_on_the_virtual_bus_reports_its_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, stdout, _ = run_cli(["hil", "--timing", "realtime", "--time-scale", "0.25", "--duration", "0.2", "--quiet",
                             "--no-plots", "--max-missed", "100", "--out", str(tmp_path)], capsys)  # fmt: skip
    assert rc == 0 and "cycle latency (sensor frames sent -> ActuatorCmd received): median" in stdout
    assert "deadline misses" in stdout and "lateness" in stdout and "jitter (wake-up interval - period)" in stdout
    assert "GC off in the loop" in stdout and "SCHED_FIFO not asked" in stdout
    rt = json.loads((tmp_path / "hil.json").read_text())["realtime"]
    assert rt["cycles"] == 200 and rt["lateness"]["n"] == 200 and rt["jitter"]["n"] == 199
    assert rt["latency"]["n"] == rt["cycles"] - rt["missing_commands"]


def test_realtime_misses_beyond_max_missed_fail_the_run_after_writing_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """At 20x real time (a 50 µs wall-clock period) no Python cycle keeps its deadline: its command is late, or
    (when the in-process ECU answers at once) the plant itself wakes more than a period late - either way the
    cycle missed real time (on a busy machine CI saw 0 late commands and every cycle an overrun)."""
    rc, _, stderr = run_cli(["hil", "--timing", "realtime", "--time-scale", "20", "--duration", "0.2", "--quiet",
                             "--no-plots", "--out", str(tmp_path)], capsys)  # fmt: skip
    rt = json.loads((tmp_path / "hil.json").read_text())["realtime"]
    assert rt["failed_cycles"] >= 20
    assert max(rt["deadline_misses"], rt["overruns"]) <= rt["failed_cycles"] <= rt["deadline_misses"] + rt["overruns"]
    assert rc == 1
    verdict = [line for line in stderr.splitlines() if "real time FAILED" in line]
    assert len(verdict) == 1 and f"{rt['failed_cycles']} of 200 deadlines missed" in verdict[0]
    assert "> 0.1 %" in verdict[0]


def test_bad_max_missed_and_refused_rt_options_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, stderr = run_cli(["hil", "--timing", "realtime", "--max-missed", "-1", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "--max-missed is a percentage" in stderr
    rc, _, stderr = run_cli(["hil", "--timing", "realtime", "--cpu", "4096", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "CPU 4096 is not available" in stderr


def test_deprecated_ecu_kind_embedded_resolves_to_in_process(calibration) -> None:
    from frac.hil import HilConfig
    from frac.road import make_road

    cfg = HilConfig(road=make_road("ramp", calibration.vehicle), duration_s=0.1, ecu="embedded")
    with pytest.warns(FracDeprecationWarning, match="'embedded' is now called 'in-process'"):
        assert cfg.resolved_ecu() == "in-process"


def test_ecu_status_figure_shows_the_bus_per_corner(calibration) -> None:
    from frac.hil import HilConfig, run_hil
    from frac.hil.results import ecu_status_figure
    from frac.road import make_road

    result = run_hil(calibration, HilConfig(road=make_road("ramp", calibration.vehicle, start_m=1.0), duration_s=0.3))
    fig = ecu_status_figure(result)
    labels = ["ActuatorCmd (N)", "CornerFault (offset per corner)", "ρ̂ (EcuRhoHat)"]
    assert [ax.get_ylabel() for ax in fig.axes] == labels
    s = result.simulation.signals
    for ax in fig.axes:
        assert [line.get_label() for line in ax.get_lines()] == ["FL", "FR", "RL", "RR"]
    for j, line in enumerate(fig.axes[0].get_lines()):
        np.testing.assert_array_equal(line.get_ydata(), s["force_commanded_n"][:, 0, j])
    assert np.max(np.abs(s["force_commanded_n"])) > 50.0  # the ramp loads the actuators


def _log_times(path: Path) -> list[float]:
    return [float(line.split(")", 1)[0][1:]) for line in path.read_text().splitlines()]


def test_bus_log_timestamps_never_go_back_under_a_flood(tmp_path: Path) -> None:
    # lockstep: 1500 frames in a 1 ms cycle used to spill past the next cycle's first frame (time going back)
    assert cli.main(["hil", "--duration", "0.01", "--fault", "flood:t=0-,per_cycle=1500", "--no-plots", "--quiet",
                     "--out", str(tmp_path / "lockstep")]) == 0  # fmt: skip
    times = _log_times(tmp_path / "lockstep" / "bus.log")
    assert len(times) > 15_000 and all(b >= a for a, b in itertools.pairwise(times))
    assert max(times) - min(times) < 0.010, "every frame stays inside its cycle (times: wall-clock start + sim)"
    # real time: frames received before others were logged used to carry their earlier receive time
    assert cli.main(["hil", "--timing", "realtime", "--time-scale", "0.2", "--duration", "0.03", "--fault",
                     "flood:t=0-,per_cycle=300", "--no-plots", "--quiet", "--max-missed", "100",
                     "--out", str(tmp_path / "rt")]) == 0  # the log is under test here, not the deadlines
    times = _log_times(tmp_path / "rt" / "bus.log")
    assert all(b >= a for a, b in itertools.pairwise(times))
    hil = json.loads((tmp_path / "rt" / "hil.json").read_text())
    assert hil["harness"]["log_timestamps_held"] >= 0 and hil["harness"]["flood_frames"] == 30 * 300


def test_the_smallest_accepted_out_of_range_value_really_faults_the_corner(calibration) -> None:
    from frac.hil import HilConfig, parse_fault, run_hil
    from frac.road import make_road

    fault = parse_fault("out_of_range:corner=FR,cycles=50-51,value=0.160003")  # just past 0.16 m once encoded
    hil = run_hil(calibration, HilConfig(road=make_road("ramp", calibration.vehicle, start_m=0.0), duration_s=0.1,
                                         faults=[fault]))  # fmt: skip
    assert hil.reference_counters.get("out_of_range", hil.ecu_counters.get("out_of_range")) == 1
    assert np.all(hil.forces_raw[50:60, 1] == 0) and hil.forces_raw[49, 1] != 0
