"""What a results folder must look like whatever happened to its run (shared by the results and signal tests)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from frac.results_dir import MANIFEST_NAME, SPILL_NAME, TEMP_PREFIX, read_manifest, verify


def assert_complete_or_marked(folder: Path, signal_name: str | None = None) -> str:
    """Either a complete run whose every file verifies, or a run marked incomplete; returns the status.

    * ``complete``: every listed file exists with its size and SHA-256, nothing else of FRAC's is
      there (no temporary file, no spill folder), metrics.json says ``"complete": true``;
    * ``interrupted`` / ``failed`` (the run had time to say so): the reason names ``signal_name``,
      every listed file verifies, no temporary file is left;
    * ``running`` (SIGKILL: nothing could be written at the end): every file the folder holds is
      either listed or a temporary (``.frac-tmp-*``) one, so ``--overwrite`` clears all of them.
    """
    doc = read_manifest(folder)
    assert doc is not None, f"{folder} has no {MANIFEST_NAME}"
    status = doc["status"]
    listed = {f["name"]: f for f in doc["files"]}
    done = [n for n, f in listed.items() if f["sha256"] is not None]
    assert verify(folder, doc, done) == [], "every file listed with a hash is exactly that file"
    present = {p.name for p in folder.iterdir()} - {MANIFEST_NAME}
    temps = {n for n in present if n.startswith(TEMP_PREFIX) or n == SPILL_NAME}
    assert present - temps <= set(listed), f"files the manifest does not know: {present - temps - set(listed)}"
    if status == "running":
        return status
    assert not temps, f"temporary files left by a run that ended: {temps}"
    assert all(f["sha256"] is not None for f in listed.values()), "an ended run lists only finished files"
    metrics_file = folder / "metrics.json"
    metrics: dict[str, Any] = (
        json.loads(metrics_file.read_text()) if metrics_file.is_file() else {"complete": True, "settings": {}}
    )
    if "controllers_requested" in metrics["settings"]:  # frac simulate: which controllers it holds, all in or not
        requested = metrics["settings"]["controllers_requested"]
        assert metrics["complete"] == (list(metrics["controllers"]) == requested)
        assert all(any(n.startswith(f"timeseries_{c}.") for n in done) for c in metrics["controllers"])
    if status == "complete":
        assert doc["reason"] is None and present == set(listed)
        assert metrics["complete"]
    else:
        assert status in ("interrupted", "failed"), status
        if signal_name is not None:
            assert doc["reason"] == signal_name
    return status
