"""SIGINT and SIGTERM mean the same in every ``frac`` command: stop, keep what is done, say so, exit 130.

:func:`stop_on_signals` (entered once, by :func:`frac.cli.main`) makes both signals raise
:class:`KeyboardInterrupt` in the main thread and sets an :class:`threading.Event` that loops can
poll (the HIL plant node does, every cycle, in case the exception lands where it is swallowed).
The results folder (:mod:`frac.results_dir`) turns the interrupt into ``"status": "interrupted"``
in its ``run.json``; :func:`frac.cli.main` prints one line and returns 130.

:func:`deferred` holds a signal back during a few lines that must not be cut (writing the
manifest): the handler notes it and the interrupt is raised when the block ends.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_last_signal: list[str] = []
_stop = threading.Event()
_deferred_depth = [0]
_pending: list[int] = []


def stop_requested() -> threading.Event:
    """Set once SIGINT or SIGTERM arrived (cleared when :func:`stop_on_signals` is entered again)."""
    return _stop


def last_signal() -> str | None:
    """Name of the signal that stopped the run (``"SIGTERM"``), None if none arrived."""
    return _last_signal[-1] if _last_signal else None


def _handler(signum: int, frame: FrameType | None) -> None:
    _stop.set()
    _last_signal.append(signal.Signals(signum).name)
    if _deferred_depth[0] > 0:
        _pending.append(signum)
        return
    raise KeyboardInterrupt


def is_interrupt(exc: BaseException) -> bool:
    """True for a KeyboardInterrupt, and for an exception raised while one was unwinding.

    A signal that lands inside a library's cleanup can come out as another exception with the
    interrupt as its ``__context__``: numpy's ``savez`` interrupted mid-write raises zipfile's
    ``ValueError: Can't close the ZIP file while there is an open writing handle``. That run was
    interrupted, not broken, and is reported so.
    """
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


@contextlib.contextmanager
def stop_on_signals() -> Iterator[threading.Event]:
    """SIGINT and SIGTERM raise KeyboardInterrupt (main thread only); the previous handlers come back after."""
    _stop.clear()
    _last_signal.clear()
    _pending.clear()
    if threading.current_thread() is not threading.main_thread():
        yield _stop
        return
    previous = {s: signal.signal(s, _handler) for s in STOP_SIGNALS}
    try:
        yield _stop
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Run the block to its end even if a stop signal arrives; the interrupt is raised afterwards."""
    _deferred_depth[0] += 1
    try:
        yield
    finally:
        _deferred_depth[0] -= 1
    if _deferred_depth[0] == 0 and _pending:
        _pending.clear()
        raise KeyboardInterrupt
