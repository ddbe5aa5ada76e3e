"""The report's files in its results folder (:class:`frac.results_dir.ResultsDir`): one run per folder, ``run.json``.

:class:`OutputFolder` is the writer :mod:`frac.report.build` uses: every file goes through
:func:`frac.results_dir.atomic_output` (temporary name, fsync, rename) and so into the folder's
``run.json`` with its size and SHA-256. Claiming the folder, refusing a non-empty one without
``--overwrite`` and the final status (``complete``, ``interrupted``, ``failed``) are the
:class:`~frac.results_dir.ResultsDir`'s (docs/results.md).
"""

from __future__ import annotations

from pathlib import Path

from frac.results_dir import ResultsDir, atomic_output


class OutputError(OSError):
    """A file of the report cannot be written; one line."""


class OutputFolder:
    """The files of one report run in a claimed :class:`ResultsDir`."""

    def __init__(self, results: ResultsDir) -> None:
        self.results = results
        self.path = results.path
        self.files: list[str] = []

    def write_bytes(self, name: str, data: bytes) -> Path:
        target = self.results.file(name)
        try:
            with atomic_output(target) as tmp:
                tmp.write_bytes(data)
        except OSError as exc:
            raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
        if name not in self.files:
            self.files.append(name)
        return target

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode("utf-8"))
