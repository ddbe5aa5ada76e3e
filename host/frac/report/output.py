"""The report's output folder: every file written under a temporary name and renamed, and a manifest.

A small local stand-in for the project's results-folder module (issue 13): :class:`OutputFolder`
has the three calls the report needs — :meth:`~OutputFolder.write_bytes`,
:meth:`~OutputFolder.write_text` and :meth:`~OutputFolder.finish` — so swapping it for the shared
one is a one-line change in :mod:`frac.report.cli`.

``run.json`` says what ran (command, settings, calibration hashes, version), when, and whether
it completed: it is written with ``"complete": false`` when the folder is opened and rewritten
with ``true`` and the list of files at the end. Files of an earlier run that this run does not
write again are removed when the folder is opened, so a folder holds one run.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

MANIFEST = "run.json"
#: what an earlier report may have left that this one replaces
OWNED_PATTERNS = ("index.html", "report.json", "fig*.png", "fig*.svg", MANIFEST)


class OutputError(OSError):
    """The folder cannot be prepared or written; one line."""


def _atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


class OutputFolder:
    """A folder that holds one report run."""

    def __init__(self, path: Path, manifest: dict[str, Any]) -> None:
        self.path = path
        self.files: list[str] = []
        self.started = time.time()
        self.manifest = {"complete": False, "started_utc": _utc(self.started), **manifest}
        try:
            path.mkdir(parents=True, exist_ok=True)
            for pattern in OWNED_PATTERNS:
                for stale in path.glob(pattern):
                    stale.unlink()
        except OSError as exc:
            raise OutputError(f"cannot prepare output folder {path}: {exc.strerror or exc}") from None
        self._write_manifest()

    def write_bytes(self, name: str, data: bytes) -> Path:
        target = self.path / name
        try:
            _atomic(target, data)
        except OSError as exc:
            raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
        if name not in self.files:
            self.files.append(name)
        return target

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode("utf-8"))

    def finish(self, **extra: Any) -> Path:
        """Mark the run complete (with ``extra`` facts such as the wall time) and list its files."""
        self.manifest.update(extra, complete=True, finished_utc=_utc(time.time()), files=sorted(self.files))
        return self._write_manifest()

    def _write_manifest(self) -> Path:
        target = self.path / MANIFEST
        try:
            _atomic(target, (json.dumps(self.manifest, indent=1) + "\n").encode("utf-8"))
        except OSError as exc:
            raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
        return target


def _utc(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))
