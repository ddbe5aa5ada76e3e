"""Bus logs other tools read: wall-clock timestamps, real dates in ASC/BLF/MF4, can-utils, python-can, cantools.

One 0.2 s lockstep HIL run per format on the virtual bus with the in-process ECU; then each log is read by
the tool a user would point at it, and the frames, times and decoded values are checked against hil.json
and the contract.
"""

from __future__ import annotations

import datetime as dt
import itertools
import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from frac.cli import main as frac_main

ROOT = Path(__file__).resolve().parents[2]
DBC = ROOT / "dbc" / "frac.dbc"
DURATION_S = 0.2


def _hil_log(out: Path, fmt: str) -> tuple[Path, dict, float, float]:
    t0 = time.time()
    rc = frac_main(["hil", "--duration", str(DURATION_S), "--no-plots", "--quiet", "--out", str(out),
                    "--log-format", fmt])  # fmt: skip
    t1 = time.time()
    assert rc == 0
    hil = json.loads((out / "hil.json").read_text())
    return out / f"bus.{fmt}", hil, t0, t1


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, dict, float, float]]:
    fmts = ["log", "asc", "blf"]
    try:
        import asammdf  # noqa: F401
    except ImportError:
        pass
    else:
        fmts.append("mf4")
    tmp = tmp_path_factory.mktemp("logs")
    return {f: _hil_log(tmp / f, f) for f in fmts}


@pytest.mark.parametrize("fmt", ["log", "asc", "blf", "mf4"])
def test_python_can_reads_every_frame_at_wall_clock_times(logs: dict, fmt: str) -> None:
    if fmt not in logs:
        pytest.skip("asammdf not installed")
    path, hil, t0, t1 = logs[fmt]
    kwargs = {"relative_timestamp": False} if fmt == "asc" else {}  # ASCReader's default: times from 0
    frames = list(can.LogReader(str(path), **kwargs))
    assert len(frames) == hil["harness"]["logged_frames"] > 0
    stamps = [m.timestamp for m in frames]
    assert all(b >= a for a, b in itertools.pairwise(stamps))
    assert t0 - 1.0 <= stamps[0] <= t1  # started at the wall clock, not at 1970
    # simulated time: the last frame is in the last 1 ms cycle of the run
    assert DURATION_S - 2e-3 <= stamps[-1] - stamps[0] < DURATION_S
    assert {m.arbitration_id for m in frames} >= {0x100, 0x110, 0x111, 0x112, 0x113, 0x300}
    assert all(m.is_fd for m in frames if fmt != "mf4" or m.is_fd is not None)


def test_asc_header_carries_todays_date(logs: dict) -> None:
    path, _, t0, _ = logs["asc"]
    head = path.read_text().splitlines()[:5]
    begin = next(line for line in head if line.startswith("Begin Triggerblock"))
    year = dt.datetime.fromtimestamp(t0).year
    assert str(year) in head[0] and str(year) in begin, head


def test_blf_header_carries_todays_date(logs: dict) -> None:
    path, _, t0, t1 = logs["blf"]
    reader = can.BLFReader(str(path))
    assert t0 - 1.0 <= reader.start_timestamp <= t1
    assert t0 - 1.0 <= reader.stop_timestamp <= t1 + 1.0


@pytest.mark.skipif(shutil.which("log2asc") is None, reason="can-utils not installed")
def test_can_utils_log2asc_reads_the_candump_log(logs: dict) -> None:
    path, hil, t0, _ = logs["log"]
    r = subprocess.run(["log2asc", "-I", str(path), "vcan0"], capture_output=True, text=True, check=True)
    lines = r.stdout.splitlines()
    assert sum(line.startswith("date ") for line in lines) == 1  # one header, not one per frame
    assert str(dt.datetime.fromtimestamp(t0).year) in lines[0]
    body = [line for line in lines if re.match(r"\s+\d+\.\d{6} CANFD", line)]
    assert len(body) == hil["harness"]["logged_frames"]
    times = [float(line.split()[0]) for line in body]
    assert times[0] == 0.0 and DURATION_S - 2e-3 <= times[-1] < DURATION_S  # relative seconds, none a second off


def test_python_can_logconvert_and_cantools_decode(logs: dict, tmp_path: Path) -> None:
    path, hil, _, _ = logs["log"]
    asc = tmp_path / "converted.asc"
    subprocess.run([sys.executable, "-m", "can.logconvert", str(path), str(asc)], check=True, capture_output=True)
    assert sum(1 for _ in can.LogReader(str(asc))) == hil["harness"]["logged_frames"]
    r = subprocess.run([sys.executable, "-m", "cantools", "decode", str(DBC)], stdin=path.open(), capture_output=True,
                       text=True, check=True)  # fmt: skip
    assert r.stdout.count("ActuatorCmd(") == hil["harness"]["actuator_commands"]
    assert r.stdout.count("SensorFL(") == DURATION_S * 1000
    assert "Unknown frame id" not in r.stdout


def test_cantools_plot_draws_a_signal_of_the_log(logs: dict, tmp_path: Path) -> None:
    path, _, _, _ = logs["log"]
    png = tmp_path / "force.png"
    subprocess.run([sys.executable, "-m", "cantools", "plot", "-o", str(png), str(DBC), "ActuatorCmd.*"],
                   stdin=path.open(), capture_output=True, text=True, check=True, env={"MPLBACKEND": "Agg",
                   "PATH": "/usr/bin:/bin"})  # fmt: skip
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
