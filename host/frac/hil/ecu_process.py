"""``frac-ecu`` (firmware/ports/linux) as a child process of the harness: find or build, start, kill, stop.

The binary is found in this order: an explicit path (``frac hil --ecu PATH``), the environment
variable ``FRAC_ECU``, else ``build/host/firmware/ports/linux/frac-ecu`` of the repository,
configured and built with CMake on demand (``cmake -S . -B build/host``, target ``frac-ecu``)
when it is missing or older than a firmware source; outside a source checkout, the ``frac-ecu`` an
installed wheel carries (``frac/_native``, :mod:`frac._resources`).

:class:`EcuProcess` starts ``frac-ecu --channel CH`` (lockstep), waits for its start-up line on
stderr (printed after the socket is bound, so no frame sent afterwards is missed), and reports
an exit at any time as :class:`~frac.hil.errors.EcuError` with the process's last stderr line.
``stop()`` sends SIGTERM and parses the counters ``frac-ecu`` prints (``frac-ecu: app.bad_crc=1``).
"""

from __future__ import annotations

import collections
import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import IO

from frac._resources import in_source_checkout, packaged_file
from frac.codegen import REPO_ROOT
from frac.hil.errors import EcuError
from frac.sil.library import cmake_build_target, newest_source_mtime

ECU_ENV_VAR = "FRAC_ECU"
DEFAULT_BUILD_DIR = REPO_ROOT / "build" / "host"
ECU_IN_BUILD = Path("firmware/ports/linux/frac-ecu")
READY_PATTERN = re.compile(r"^frac-ecu: .* mode, law ")
_SOURCE_SUFFIXES = frozenset({".c", ".h", ".cmake", ".txt"})
COUNTER_PATTERN = re.compile(r"^frac-ecu: (app|port|xcp)\.(\w+)=(\d+)\s*$")
SOURCE_DIRS = ("firmware/src", "firmware/include", "firmware/generated", "firmware/cmake", "firmware/ports/linux")


def build_ecu(build_dir: Path = DEFAULT_BUILD_DIR) -> Path:
    """Configure (if needed) and build the ``frac-ecu`` target into ``build_dir``; return the binary."""
    # configure every time: an old build tree may predate the frac-ecu target
    cmake_build_target(build_dir, "frac-ecu", [], EcuError, f"pass --ecu PATH / set {ECU_ENV_VAR} to a built frac-ecu")
    path = build_dir / ECU_IN_BUILD
    if not path.is_file():
        raise EcuError(f"cmake built target frac-ecu but {path} does not exist")
    return path


def find_ecu(path: Path | None = None, build: bool = True) -> Path:
    """The ``frac-ecu`` to run: ``path``, ``$FRAC_ECU``, else build/host (built or rebuilt if stale)."""
    explicit = path if path is not None else (Path(os.environ[ECU_ENV_VAR]) if os.environ.get(ECU_ENV_VAR) else None)
    if explicit is not None:
        if not explicit.is_file():
            raise EcuError(f"ECU binary {explicit} not found")
        if not os.access(explicit, os.X_OK):
            raise EcuError(f"ECU binary {explicit} is not executable")
        return explicit
    if not in_source_checkout():
        packaged = packaged_file(ECU_IN_BUILD.name)
        if packaged is None:
            raise EcuError(f"this frac installation carries no frac-ecu: pass --ecu PATH or set {ECU_ENV_VAR}")
        return packaged
    default = DEFAULT_BUILD_DIR / ECU_IN_BUILD
    stale = not default.is_file() or default.stat().st_mtime < newest_source_mtime(SOURCE_DIRS, _SOURCE_SUFFIXES)
    if build and stale:
        return build_ecu(DEFAULT_BUILD_DIR)
    if not default.is_file():
        raise EcuError(f"{default} not found; build it (cmake --build build/host --target frac-ecu) or pass --ecu PATH")
    return default


def _exit_text(rc: int) -> str:
    if rc < 0:
        try:
            return f"signal {signal.Signals(-rc).name}"
        except ValueError:
            return f"signal {-rc}"
    return f"status {rc}"


class EcuProcess:
    """One ``frac-ecu`` child on a SocketCAN channel; restartable (fault injection kills it)."""

    synchronous = False
    name = "process"

    def __init__(self, binary: Path, channel: str, ready_timeout_s: float = 10.0, extra_args: tuple[str, ...] = ()):
        self.binary = binary
        self.channel = channel
        self.ready_timeout_s = ready_timeout_s
        self.extra_args = extra_args
        self.proc: subprocess.Popen[str] | None = None
        self.restarts = 0
        self.killed = False
        self._stderr: collections.deque[str] = collections.deque(maxlen=50)
        self._stdout: list[str] = []
        self._ready = threading.Event()
        self._threads: list[threading.Thread] = []
        self.final_counters: dict[str, int] = {}

    # ------------------------------------------------------------------ life cycle
    def start(self) -> None:
        """Start the process and wait until it reports it is listening; :class:`EcuError` otherwise."""
        cmd = [str(self.binary), "--channel", self.channel, *self.extra_args]
        self._ready.clear()
        self._stderr.clear()
        self._stdout = []
        try:
            self.proc = subprocess.Popen(
                cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1
            )
        except OSError as exc:
            raise EcuError(f"cannot start ECU {self.binary}: {exc.strerror or exc}") from None
        assert self.proc.stdout is not None and self.proc.stderr is not None
        self._threads = [
            threading.Thread(target=self._read, args=(self.proc.stderr, True), daemon=True),
            threading.Thread(target=self._read, args=(self.proc.stdout, False), daemon=True),
        ]
        for t in self._threads:
            t.start()
        deadline = time.monotonic() + self.ready_timeout_s
        while not self._ready.wait(0.01):
            if self.proc.poll() is not None:
                self._join_readers()
                raise EcuError(f"{self.binary.name} exited with {_exit_text(self.proc.returncode)} before it was "
                               f"ready: {self.last_error_line() or 'no output'}")  # fmt: skip
            if time.monotonic() > deadline:
                self._terminate(signal.SIGKILL)
                last = self.last_error_line() or "none"
                raise EcuError(
                    f"{self.binary.name} did not report ready on {self.channel} within "
                    f"{self.ready_timeout_s:g} s (last output: {last})"
                )
        self.killed = False

    def _read(self, stream: IO[str], is_stderr: bool) -> None:
        for line in stream:
            line = line.rstrip("\n")
            if is_stderr:
                self._stderr.append(line)
                if READY_PATTERN.match(line):
                    self._ready.set()
            else:
                self._stdout.append(line)

    def _join_readers(self) -> None:
        for t in self._threads:
            t.join(timeout=2.0)

    def stderr_lines(self) -> list[str]:
        """The last 50 lines the process wrote to stderr (start-up notes, warnings), oldest first."""
        return list(self._stderr)

    def last_error_line(self) -> str:
        lines = [ln for ln in self._stderr if ln.strip()]
        return lines[-1].strip() if lines else ""

    def wait_ready(self, timeout_s: float = 0.0) -> None:
        """Nothing to do after :meth:`start` (it waits); kept for the endpoint interface."""

    def check(self, where: str) -> None:
        """Raise :class:`EcuError` if the process has exited (unless it was killed on purpose)."""
        if self.killed or self.proc is None:
            return
        rc = self.proc.poll()
        if rc is not None:
            self._join_readers()
            raise EcuError(f"{self.binary.name} exited with {_exit_text(rc)} {where}: "
                           f"{self.last_error_line() or 'no output'}")  # fmt: skip

    def _terminate(self, sig: signal.Signals) -> int | None:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5.0)
        self._join_readers()
        return self.proc.returncode

    def kill(self) -> None:
        """SIGKILL (fault injection): the ECU stops answering at once, prints nothing."""
        self.killed = True
        self._terminate(signal.SIGKILL)

    def restart(self) -> None:
        """Start a fresh process (after :meth:`kill`)."""
        if self.proc is not None and self.proc.poll() is None:
            self._terminate(signal.SIGKILL)
        self.restarts += 1
        self.start()

    def service(self) -> None:
        """Nothing: the process serves the bus on its own."""

    def close(self) -> dict[str, int]:
        """SIGTERM, wait, and the counters ``frac-ecu`` printed (``app.*`` bare, ``port.*``/``xcp.*`` prefixed)."""
        if self.proc is not None and not self.killed:
            self._terminate(signal.SIGTERM)
        counters: dict[str, int] = {}
        for line in self._stdout:
            m = COUNTER_PATTERN.match(line)
            if m:
                key = m.group(2) if m.group(1) == "app" else f"{m.group(1)}.{m.group(2)}"
                counters[key] = int(m.group(3))
        counters["restarts"] = self.restarts
        self.final_counters = counters
        return counters


class ExternalEcu:
    """An ECU the harness does not run (a real board on ``can0``, a ``frac-ecu`` started elsewhere)."""

    synchronous = False
    name = "external"
    killed = False

    def service(self) -> None:
        """Nothing: the ECU serves the bus on its own."""

    def check(self, where: str) -> None:
        """Nothing can be checked from here."""

    def wait_ready(self, timeout_s: float = 0.0) -> None:
        """Nothing to wait for."""

    def kill(self) -> None:
        raise EcuError("cannot kill an external ECU (ecu_kill needs an ECU the harness runs)")

    def restart(self) -> None:
        raise EcuError("cannot restart an external ECU")

    def close(self) -> dict[str, int]:
        return {}
