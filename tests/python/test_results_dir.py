"""Results folders a reader can trust (frac.results_dir, docs/results.md): atomic files, the run.json manifest,
one run per folder, --overwrite that deletes only FRAC's files, frac compare that refuses incomplete runs."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from results_check import assert_complete_or_marked

from frac import cli
from frac.results_dir import (
    MANIFEST_NAME,
    ResultsDir,
    ResultsDirError,
    atomic_output,
    read_manifest,
    sha256_of,
    write_text_atomic,
)

SIM = ["simulate", "--controller", "passive", "--duration", "0.05", "--no-plots", "--quiet"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = write_text_atomic(tmp_path / "a.json", "old\n")
    with pytest.raises(KeyboardInterrupt), atomic_output(target) as tmp:
        tmp.write_text("half of the new")
        raise KeyboardInterrupt  # a signal in the middle of the write
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_the_manifest_lists_command_versions_calibration_and_every_file(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert cli.main([*SIM, "--controller", "passive,frac", "--out", str(out)]) == 0
    doc = read_manifest(out)
    assert doc is not None and doc["schema"] == "frac-run/1" and doc["command"] == "simulate"
    assert doc["argv"] == ["frac", *SIM, "--controller", "passive,frac", "--out", str(out)]
    assert doc["status"] == "complete" and doc["reason"] is None and doc["ended_utc"] >= doc["started_utc"]
    assert {"frac", "python", "numpy", "cantools"} <= set(doc["versions"])
    (cal,) = doc["calibrations"]
    assert cal["sha256"] == sha256_of(Path(cal["path"]))
    names = {f["name"]: f for f in doc["files"]}
    assert set(names) == {"metrics.json", "timeseries_passive.npz", "timeseries_frac.npz"}
    for name, entry in names.items():
        assert entry["bytes"] == (out / name).stat().st_size and entry["sha256"] == sha256_of(out / name)
    assert assert_complete_or_marked(out) == "complete"


def test_a_second_run_into_a_folder_is_refused_and_overwrite_removes_only_frac_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "hil"
    assert cli.main(["hil", "--duration", "0.05", "--quiet", "--out", str(out), "--road-option", "start_m=0"]) == 0
    first = {p.name for p in out.iterdir()}
    assert {"bus.log", "body.png", "ecu_status.png", "hil.json"} <= first
    (out / "my-notes.txt").write_text("mine")
    capsys.readouterr()
    assert cli.main(["hil", "--duration", "0.05", "--quiet", "--no-plots", "--out", str(out), "--log-format",
                     "none"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"frac: error: {out} is not empty (it holds a complete run of 'frac hil', started ")
    assert {p.name for p in out.iterdir()} == first | {"my-notes.txt"}, "a refused run changes nothing"
    # was: the previous run's bus.log and PNGs beside the new hil.json
    assert cli.main(["hil", "--duration", "0.05", "--quiet", "--no-plots", "--out", str(out), "--log-format", "none",
                     "--overwrite"]) == 0  # fmt: skip
    assert {p.name for p in out.iterdir()} == {"run.json", "metrics.json", "hil.json", "timeseries_frac-fixed.npz",
                                               "my-notes.txt"}, "the user's file stays"  # fmt: skip
    (out / "my-notes.txt").unlink()
    assert assert_complete_or_marked(out) == "complete"


def test_overwrite_refuses_a_folder_frac_cannot_account_for(tmp_path: Path) -> None:
    (tmp_path / "results.csv").write_text("someone's data")
    rd = ResultsDir(tmp_path, "simulate", overwrite=True)
    with pytest.raises(ResultsDirError, match=r"holds files but no run\.json: FRAC cannot tell its files from yours"):
        rd.claim()
    assert [p.name for p in tmp_path.iterdir()] == ["results.csv"]


def test_overwrite_refuses_a_folder_another_live_run_writes_to(tmp_path: Path) -> None:
    parent = ResultsDir(tmp_path, "simulate")
    parent.claim()
    doc = json.loads((tmp_path / MANIFEST_NAME).read_text())
    doc["pid"] = os.getppid()  # a process that is alive: pytest's parent
    (tmp_path / MANIFEST_NAME).write_text(json.dumps(doc))
    with pytest.raises(ResultsDirError, match=rf"another frac run \(pid {os.getppid()}\) is writing there"):
        ResultsDir(tmp_path, "simulate", overwrite=True).claim()


def test_a_failed_run_says_why(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "hil"
    assert cli.main(["hil", "--external-ecu", "--response-timeout", "0.2", "--quiet", "--out", str(out)]) == 2
    doc = read_manifest(out)
    assert doc is not None and doc["status"] == "failed"
    assert doc["reason"].startswith("no answer from the ECU for cycle 0 (t = 0.000 s)")
    assert assert_complete_or_marked(out) == "failed"
    capsys.readouterr()
    assert cli.main(["compare", str(out), str(out)]) == 2
    assert "holds a failed run of 'frac hil' (no answer from the ECU" in capsys.readouterr().err


def test_compare_refuses_incomplete_modified_or_unknown_runs_unless_asked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        assert cli.main([*SIM, "--out", str(d)]) == 0
    assert cli.main(["compare", str(a), str(b), "--tolerance", "0"]) == 0
    metrics = json.loads((b / "metrics.json").read_text())
    metrics["controllers"]["passive"]["bounce_peak_m"] = 0.0  # a hand edit after the run
    (b / "metrics.json").write_text(json.dumps(metrics))
    capsys.readouterr()
    assert cli.main(["compare", str(a), str(b)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"frac: error: {b}: metrics.json changed after the run (size or "
        "SHA-256 differs from run.json); --allow-incomplete compares it anyway"
    )
    assert cli.main(["compare", str(a), str(b), "--allow-incomplete"]) == 0
    (a / MANIFEST_NAME).unlink()
    assert cli.main(["compare", str(a), str(b), "--allow-incomplete"]) == 0
    assert "has no run.json (not written by this FRAC: unknown provenance); compared anyway" in capsys.readouterr().err
    assert cli.main(["compare", str(a), str(b)]) == 2


def test_metrics_of_an_interrupted_simulate_say_they_are_incomplete(tmp_path: Path, monkeypatch) -> None:
    import frac.simulate as simulate_module

    real = simulate_module.simulate
    calls = []

    def stop_at_the_second(*args, **kwargs):  # SIGINT late in a run, after the first controller
        calls.append(args[1])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(simulate_module, "simulate", stop_at_the_second)
    out = tmp_path / "sim"
    assert cli.main([*SIM, "--controller", "passive,frac", "--out", str(out)]) == 130
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and list(metrics["controllers"]) == ["passive"]
    assert metrics["settings"]["controllers_requested"] == ["passive", "frac"]
    assert assert_complete_or_marked(out, "SIGINT") == "interrupted"


def test_a_signal_that_surfaces_as_a_cleanup_error_is_still_an_interrupt(tmp_path: Path, monkeypatch) -> None:
    """Found by CI under load: SIGINT inside numpy's savez made zipfile raise ``ValueError: Can't close the ZIP
    file while there is an open writing handle`` with the KeyboardInterrupt as its context; the run was marked
    'failed' and frac exited 70 (internal error). It is an interrupt: run.json 'interrupted', exit 130."""
    import numpy as np

    def interrupted_savez(*args: object, **kwargs: object) -> None:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise ValueError("Can't close the ZIP file while there is an open writing handle on it.") from None

    monkeypatch.setattr(np, "savez_compressed", interrupted_savez)
    out = tmp_path / "sim"
    assert cli.main([*SIM, "--out", str(out)]) == 130
    assert assert_complete_or_marked(out, "SIGINT") == "interrupted"
    assert not any(p.name.startswith(".frac-tmp") for p in out.iterdir())
