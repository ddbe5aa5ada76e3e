"""SIGINT, SIGTERM and SIGKILL at several points of a ``frac simulate`` run: what is left on disk is either a
complete run or one marked incomplete (docs/results.md), and SIGINT and SIGTERM end the same way (exit 130).

Points of the run, each found by watching the process from outside:

* ``early``: the first progress line (the first controller is running, only run.json exists);
* ``writing``: a file appears under its temporary name (``.frac-tmp-*``: a time series or a plot is being
  written; polled every millisecond, so the signal lands during the write or right after it);
* ``late``: the last controller's time series is in place (the plots are being drawn).

The runs of one signal go in parallel (they mostly wait for Python to start), so the module takes about
half a minute on two cores.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from results_check import assert_complete_or_marked

from frac import cli
from frac.results_dir import TEMP_PREFIX, read_manifest

CONTROLLERS = ("passive", "frac", "pid")
RUN = [sys.executable, "-m", "frac.cli", "simulate", "--controller", ",".join(CONTROLLERS), "--road", "iso8608",
       "--duration", "6"]  # fmt: skip
POINTS = ("early", "writing", "late")
TIMEOUT_S = 120.0


class Watched:
    """One ``frac simulate`` subprocess and the moment to signal it."""

    def __init__(self, out: Path, point: str) -> None:
        self.out, self.point = out, point
        self.proc = subprocess.Popen([*RUN, "--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
        self.stderr = b""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        while chunk := self.proc.stderr.read1(4096):  # type: ignore[attr-defined]
            self.stderr += chunk

    def due(self) -> bool:
        if self.point == "early":
            return b"%" in self.stderr
        if self.point == "writing":
            try:
                names = [p.name for p in self.out.iterdir()]
            except FileNotFoundError:
                return False
            return any(n.startswith(TEMP_PREFIX) and not n.endswith("run.json") for n in names)
        return (self.out / f"timeseries_{CONTROLLERS[-1]}.npz").exists()

    def finish(self) -> tuple[int, str]:
        self.proc.wait(timeout=TIMEOUT_S)
        self._reader.join(timeout=10)
        return self.proc.returncode, self.stderr.decode(errors="replace")


def _signal_all(tmp_path: Path, sig: signal.Signals) -> dict[str, tuple[int, str, Path]]:
    runs = {p: Watched(tmp_path / p, p) for p in POINTS}
    pending = dict(runs)
    deadline = time.monotonic() + TIMEOUT_S
    while pending:
        assert time.monotonic() < deadline, f"no trigger for {list(pending)}"
        for p, w in list(pending.items()):
            if w.due() or w.proc.poll() is not None:
                if w.proc.poll() is None:
                    w.proc.send_signal(sig)
                del pending[p]
        time.sleep(0.001)
    return {p: (*w.finish(), w.out) for p, w in runs.items()}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_and_sigterm_keep_what_is_done_and_mark_the_run_interrupted(tmp_path: Path, sig: signal.Signals):
    for point, (rc, err, out) in _signal_all(tmp_path, sig).items():
        assert "Traceback" not in err, (point, err)
        status = assert_complete_or_marked(out, sig.name)
        if rc == 0:  # the run was already past its last write when the signal came
            assert status == "complete", point
            continue
        assert rc == 130 and status == "interrupted", (point, rc, status, err)
        assert err.strip().splitlines()[-1] == (f"frac: interrupted by {sig.name}: what was done is in {out}, marked "
                                                "'interrupted' in its run.json"), point  # fmt: skip
        assert cli.main(["compare", str(out), str(out)]) == 2, "frac compare refuses an interrupted run"


def test_sigkill_leaves_a_folder_marked_running_that_overwrite_clears_completely(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for point, (rc, _, out) in _signal_all(tmp_path, signal.SIGKILL).items():
        assert rc == -signal.SIGKILL, point
        assert assert_complete_or_marked(out) == "running", point
        assert cli.main(["compare", str(out), str(out)]) == 2
        assert "holds a running run of 'frac simulate'" in capsys.readouterr().err
        # the case of issue 13: a second run must not sit next to the killed run's files
        assert cli.main(["simulate", "--controller", "passive", "--duration", "0.05", "--no-plots", "--quiet",
                         "--out", str(out)]) == 2  # fmt: skip
        assert cli.main(["simulate", "--controller", "passive", "--duration", "0.05", "--no-plots", "--quiet",
                         "--out", str(out), "--overwrite"]) == 0  # fmt: skip
        doc = read_manifest(out)
        assert doc is not None and doc["status"] == "complete"
        assert {p.name for p in out.iterdir()} == {"run.json", "metrics.json", "timeseries_passive.npz"}, point
