"""A results folder a reader can trust: one run per folder, files written atomically, a ``run.json`` manifest.

Every command that writes a folder (``frac simulate``, ``frf``, ``sweep``, ``hil``, ``frontier``)
claims it through :class:`ResultsDir` and writes each file through :func:`atomic_output`:

* **atomic files**: the bytes go to ``.frac-tmp-<pid>-<name>`` in the same folder, are flushed
  to disk (fsync) and renamed over ``<name>`` (``os.replace``), so a reader sees the old file or
  the new one, never half of one, whatever signal arrives;
* **the manifest** ``run.json`` (docs/results.md): command line, versions, calibration hashes,
  start and end, ``status`` (``running`` while the run is on, then ``complete``,
  ``interrupted`` or ``failed`` with the reason) and every file with its size and SHA-256.
  A file is entered as pending before its rename and with its hash after it, so even a run
  killed with SIGKILL (status stays ``running``) lists every file it may have left;
* **one run per folder**: a folder that holds anything is refused unless ``--overwrite``,
  which deletes only what the previous ``run.json`` lists (and FRAC's temporary files) first.

:func:`read_manifest` and :func:`verify` are the reader's side (``frac compare``).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import math
import os
import platform
import shutil
import socket
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from frac import __version__, interrupts

MANIFEST_NAME = "run.json"
SCHEMA = "frac-run/1"
STATUSES = ("running", "complete", "interrupted", "failed")
TEMP_PREFIX = ".frac-tmp-"
SPILL_NAME = ".frac-spill"  # recordings streamed to disk during a run (frac.resources), removed at its end
_VERSIONED = ("numpy", "scipy", "numba", "matplotlib", "python-can", "cantools")

_ACTIVE: dict[Path, ResultsDir] = {}


class ResultsDirError(ValueError):
    """A results folder that cannot be used as asked; one line."""


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not every file system lets a directory be opened
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def temp_name(path: Path) -> Path:
    """The temporary name of ``path`` while it is written (same folder and suffix, so writers pick the format)."""
    return path.with_name(f"{TEMP_PREFIX}{os.getpid()}-{path.name}")


@contextlib.contextmanager
def _replaced_atomically(path: Path) -> Iterator[Path]:
    tmp = temp_name(path)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[Path]:
    """Write ``path`` atomically: yield a temporary path to write, then fsync and rename it over ``path``.

    If a :class:`ResultsDir` owns the folder, the file is entered in its manifest (pending before
    the rename, with size and hash after). On any exception the temporary file is removed.
    """
    owner = _ACTIVE.get(path.parent.resolve())
    if owner is not None:
        owner._announce(path.name)
    with _replaced_atomically(path) as tmp:
        yield tmp
    if owner is not None:
        owner._record(path.name)


def json_clean(obj: object) -> object:
    """``obj`` with non-finite floats as None and numpy scalars as Python numbers (strict JSON), recursively."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_clean(v) for v in obj]
    item = getattr(obj, "item", None)  # numpy scalars (np.generic), without importing numpy here
    if item is not None and not isinstance(obj, (str, bytes)) and getattr(obj, "ndim", None) == 0:
        return json_clean(item())
    return obj


def write_text_atomic(path: Path, text: str) -> Path:
    """``path.write_text(text)`` through :func:`atomic_output` (UTF-8, ``\\n`` line ends)."""
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")
    return path


def write_json_atomic(path: Path, doc: object, indent: int = 2) -> Path:
    """JSON (no NaN: write them as null first) through :func:`atomic_output`."""
    return write_text_atomic(path, json.dumps(doc, indent=indent, allow_nan=False) + "\n")


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"frac": __version__, "python": platform.python_version()}
    for name in _VERSIONED:
        with contextlib.suppress(metadata.PackageNotFoundError):
            out[name] = metadata.version(name)
    return out


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """The folder's ``run.json`` as a dict; None when there is none; ResultsDirError when it is unreadable."""
    path = folder / MANIFEST_NAME
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        raise ResultsDirError(f"{path} is not a readable run manifest (cut short or edited)") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA or doc.get("status") not in STATUSES:
        raise ResultsDirError(f"{path} is not a FRAC run manifest ({SCHEMA})")
    return doc


def describe(doc: dict[str, Any]) -> str:
    """``an interrupted run of 'frac simulate' (SIGTERM), started 2024-...Z``."""
    status = doc["status"]
    article = "an" if status[0] in "aeiou" else "a"
    reason = f" ({doc['reason']})" if doc.get("reason") else ""
    return f"{article} {status} run of 'frac {doc.get('command', '?')}'{reason}, started {doc.get('started_utc', '?')}"


def verify(folder: Path, doc: dict[str, Any], names: Sequence[str]) -> list[str]:
    """Problems of the files ``names`` against the manifest (missing, not listed, size or SHA-256 differs)."""
    listed = {f["name"]: f for f in doc.get("files", []) if isinstance(f, dict) and "name" in f}
    problems = []
    for name in names:
        entry = listed.get(name)
        path = folder / name
        if entry is None or entry.get("sha256") is None:
            problems.append(f"{name} is not in {MANIFEST_NAME}")
        elif not path.is_file():
            problems.append(f"{name} is missing")
        elif path.stat().st_size != entry.get("bytes") or sha256_of(path) != entry["sha256"]:
            problems.append(f"{name} changed after the run (size or SHA-256 differs from {MANIFEST_NAME})")
    return problems


class ResultsDir:
    """One run's claim on a folder; use as a context manager around the run.

    ``with ResultsDir(out, "simulate", overwrite=args.overwrite, calibrations=[cal.source]) as rd:``
    claims the folder (or raises :class:`ResultsDirError`), and on leaving writes the final
    status: ``complete``, ``interrupted`` (KeyboardInterrupt: SIGINT or SIGTERM, also when it surfaced as
    another exception raised during its unwinding, see :func:`frac.interrupts.is_interrupt`) or ``failed``
    (any other exception, whose first line is the reason; the exception propagates).
    """

    def __init__(
        self,
        path: Path,
        command: str,
        *,
        overwrite: bool = False,
        calibrations: Sequence[str | Path] = (),
        argv: Sequence[str] | None = None,
        settings: dict[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        self.command = command
        self.overwrite = overwrite
        self.argv = list(sys.argv if argv is None else argv)
        self.calibrations = [Path(c) for c in calibrations]
        self.settings = dict(settings or {})
        self._files: dict[str, dict[str, Any]] = {}
        self._doc: dict[str, Any] = {}
        self._claimed = False

    # ------------------------------------------------------------------ claiming the folder
    def __enter__(self) -> ResultsDir:
        self.claim()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: object) -> None:
        if not self._claimed:
            return
        if exc is None:
            self.finish("complete")
        elif interrupts.is_interrupt(exc):
            self.finish("interrupted", interrupts.last_signal() or "SIGINT")
        else:
            text = str(exc).strip().splitlines()
            self.finish("failed", text[0] if text else type(exc).__name__)

    def _clear_previous(self) -> None:
        """--overwrite: delete what the previous run.json lists, its temporaries and spill folder; nothing else."""
        doc = read_manifest(self.path)
        if doc is None:
            raise ResultsDirError(
                f"{self.path} holds files but no {MANIFEST_NAME}: FRAC cannot tell its files from yours, so "
                "--overwrite deletes nothing there; empty it or choose another --out"
            )
        if doc["status"] == "running" and doc.get("host") == socket.gethostname() and _alive(doc.get("pid")):
            raise ResultsDirError(f"{self.path}: another frac run (pid {doc['pid']}) is writing there")
        for entry in doc.get("files", []):
            name = entry.get("name") if isinstance(entry, dict) else None
            if isinstance(name, str) and "/" not in name and name not in ("", ".", ".."):
                with contextlib.suppress(FileNotFoundError):
                    (self.path / name).unlink()
        for leftover in self.path.glob(f"{TEMP_PREFIX}*"):
            with contextlib.suppress(FileNotFoundError):
                leftover.unlink()
        shutil.rmtree(self.path / SPILL_NAME, ignore_errors=True)
        (self.path / MANIFEST_NAME).unlink()

    def claim(self) -> None:
        """Refuse a non-empty folder (unless overwrite: clear FRAC's files), then write run.json ``running``."""
        try:
            if self.path.exists() and not self.path.is_dir():
                raise ResultsDirError(f"--out {self.path} is a file, not a folder")
            if self.path.is_dir() and any(self.path.iterdir()):
                if not self.overwrite:
                    try:
                        doc = read_manifest(self.path)
                        what = describe(doc) if doc else f"{sum(1 for _ in self.path.iterdir())} entries, no run.json"
                    except ResultsDirError:
                        what = f"an unreadable {MANIFEST_NAME}"
                    raise ResultsDirError(
                        f"{self.path} is not empty (it holds {what}): one folder holds one run; give --overwrite to "
                        "replace FRAC's files there, or choose another --out"
                    )
                self._clear_previous()
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultsDirError(f"cannot use output folder {self.path}: {exc.strerror or exc}") from None
        self._doc = {
            "schema": SCHEMA,
            "command": self.command,
            "argv": self.argv,
            "cwd": os.getcwd(),
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "versions": _versions(),
            "calibrations": [{"path": str(c), "sha256": _hash_or_none(c)} for c in self.calibrations],
            "settings": self.settings,
            "started_utc": _now(),
            "ended_utc": None,
            "status": "running",
            "reason": None,
            "files": [],
        }
        self._write_manifest()
        self._claimed = True
        _ACTIVE[self.path.resolve()] = self

    # ------------------------------------------------------------------ files
    def file(self, name: str) -> Path:
        """The path of ``name`` in the folder (write it with :func:`atomic_output`)."""
        return self.path / name

    def spill_dir(self) -> Path:
        """A hidden folder for recordings streamed to disk during the run (removed when the run ends)."""
        d = self.path / SPILL_NAME
        d.mkdir(exist_ok=True)
        return d

    def _announce(self, name: str) -> None:
        if name not in self._files:
            self._files[name] = {"name": name, "bytes": None, "sha256": None}
            self._write_manifest()

    def _record(self, name: str) -> None:
        path = self.path / name
        self._files[name] = {"name": name, "bytes": path.stat().st_size, "sha256": sha256_of(path)}
        self._write_manifest()

    def _write_manifest(self) -> None:
        self._doc["files"] = list(self._files.values())
        with interrupts.deferred(), _replaced_atomically(self.path / MANIFEST_NAME) as tmp:
            tmp.write_text(json.dumps(self._doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")

    def finish(self, status: str, reason: str | None = None) -> None:
        """Write the final status; files announced but never renamed into place are dropped from the list."""
        if status not in STATUSES[1:]:
            raise ValueError(f"unknown final status {status!r}")
        _ACTIVE.pop(self.path.resolve(), None)
        shutil.rmtree(self.path / SPILL_NAME, ignore_errors=True)
        for name, entry in list(self._files.items()):
            if entry["sha256"] is None:
                if (self.path / name).is_file():
                    self._record(name)
                else:
                    del self._files[name]
        self._doc.update(status=status, reason=reason, ended_utc=_now())
        self._write_manifest()
        self._claimed = False


def _hash_or_none(path: Path) -> str | None:
    try:
        return sha256_of(path)
    except OSError:
        return None


def _alive(pid: object) -> bool:
    if not isinstance(pid, int) or pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
