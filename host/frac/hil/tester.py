"""Tester actions during a HIL run: change the ECU's mode, reset its adaptation (TesterCmd, 0x200).

From the command line (``frac hil --tester SPEC``, repeatable)::

    TIME_S:ACTION[,ACTION]      ACTION = mode=passive|constant-gains|fuzzy  or  reset

    --tester 2.0:mode=passive   --tester 3.0:reset   --tester 4.0:mode=fuzzy,reset

The TesterCmd of an action at time ``t`` goes out in control cycle ``k = round(t / T)``, before
that cycle's sensor frames, so the ECU applies it before its step ``k`` (the same point at which
``frac simulate``'s ``commands`` hook acts: :func:`sil_commands`). Actions must be at least
TesterCmd's minimum gap (10 ms, ``GenMsgDelayTime``) apart; both of one cycle go in one frame.

Every TesterCmd is authenticated (docs/security.md): a new freshness value per frame
(:class:`frac.secoc.FreshnessCounter`, moved forward to the ECU's ``EcuStatus.FreshnessLatest`` by
:meth:`Tester.sync`) and the truncated AES-128-CMAC under the tester's key (default: the public
development key of the benches).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import can

from frac.can_contract import (
    TESTER_MESSAGE,
    Mode,
    counter_next,
    counter_previous,
    load_database,
    message_period_ms,
    tester_secoc_bits,
)
from frac.controllers import Controller, ControllerError
from frac.controllers.frac_law import MODES, resolve_mode
from frac.hil.errors import SpecError
from frac.hil.frames import tester_frame
from frac.secoc import DEVELOPMENT_KEY, FreshnessCounter


def _min_gap_s() -> float:
    gap_ms = message_period_ms(load_database().get_message_by_name(TESTER_MESSAGE))
    assert gap_ms is not None  # the contract check requires GenMsgDelayTime of a spontaneous message
    return gap_ms / 1000.0


#: the least time between two TesterCmd frames: the DBC's GenMsgDelayTime of TesterCmd (10 ms)
MIN_GAP_S = _min_gap_s()


@dataclass(frozen=True)
class TesterAction:
    """At ``time_s``: switch to ``mode`` (a name of :data:`MODES`; None = keep) and/or reset the adaptation."""

    __test__ = False  # not a pytest class

    time_s: float
    mode: str | None = None
    reset_adaptation: bool = False

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_s) or self.time_s < 0:
            raise SpecError(f"tester action time must be a finite number >= 0 s, got {self.time_s}")
        if self.mode is not None and self.mode not in MODES:
            raise SpecError(f"tester mode {self.mode!r}: choose one of {', '.join(MODES)}")
        if self.mode is None and not self.reset_adaptation:
            raise SpecError(f"tester action at {self.time_s:g} s does nothing: give mode=... and/or reset")

    def describe(self) -> str:
        what = [f"mode={self.mode}"] if self.mode else []
        return f"{self.time_s:g}:" + ",".join([*what, *(["reset"] if self.reset_adaptation else [])])


def parse_tester_action(text: str) -> TesterAction:
    """A :class:`TesterAction` from ``TIME_S:ACTION[,ACTION]``; :class:`SpecError` otherwise."""
    time_text, colon, rest = text.strip().partition(":")
    if not colon:
        raise SpecError(
            f"tester action {text!r}: want TIME_S:mode=passive|constant-gains|fuzzy and/or reset, e.g. 2.0:reset"
        )
    try:
        t = float(time_text)
    except ValueError:
        raise SpecError(f"tester action {text!r}: {time_text!r} is not a time in seconds") from None
    mode: str | None = None
    reset = False
    for item in (p.strip().lower() for p in rest.split(",") if p.strip()):
        if item in ("reset", "reset_adaptation", "reset-adaptation"):
            reset = True
        elif item.startswith("mode="):
            mode = item.removeprefix("mode=").strip()
            try:
                mode = resolve_mode(mode)
            except ControllerError:
                raise SpecError(f"tester mode {mode!r}: choose one of {', '.join(MODES)}") from None
        else:
            raise SpecError(f"tester action {text!r}: {item!r} is not mode=passive|constant-gains|fuzzy or reset")
    return TesterAction(t, mode, reset)


def schedule(actions: Sequence[TesterAction], period_s: float) -> dict[int, TesterAction]:
    """Actions by control cycle; actions of one cycle merged; closer than 10 ms apart is an error."""
    by_cycle: dict[int, TesterAction] = {}
    for a in sorted(actions, key=lambda a: a.time_s):
        k = round(a.time_s / period_s)
        if k in by_cycle:
            b = by_cycle[k]
            if b.mode is not None and a.mode is not None and b.mode != a.mode:
                raise SpecError(f"tester actions at {b.time_s:g} s and {a.time_s:g} s ask for two modes in one cycle")
            by_cycle[k] = TesterAction(b.time_s, b.mode or a.mode, b.reset_adaptation or a.reset_adaptation)
        else:
            by_cycle[k] = a
    ordered = sorted(by_cycle)
    for k0, k1 in itertools.pairwise(ordered):
        if (k1 - k0) * period_s < MIN_GAP_S - 1e-12:
            raise SpecError(f"tester actions at {by_cycle[k0].time_s:g} s and {by_cycle[k1].time_s:g} s are closer "
                            f"than TesterCmd's minimum gap of {MIN_GAP_S * 1e3:g} ms")  # fmt: skip
    return by_cycle


class Tester:
    """Builds the authenticated TesterCmd frames of a schedule: alive counter +1 and a new freshness per command."""

    __test__ = False  # not a pytest class

    def __init__(self, actions: Sequence[TesterAction], period_s: float, key: bytes = DEVELOPMENT_KEY) -> None:
        self.actions = list(actions)
        self.by_cycle = schedule(self.actions, period_s)
        self.key = key
        self.freshness = FreshnessCounter(tester_secoc_bits()[1])
        self.counter = 0
        self.sent = 0

    def frame(self, k: int, freeze_counter: bool = False) -> can.Message | None:
        """The TesterCmd of cycle ``k``, or None. ``freeze_counter``: reuse the previous alive counter (fault;
        the freshness still advances, so the ECU acts on it: the counter is informational)."""
        a = self.by_cycle.get(k)
        if a is None:
            return None
        counter = counter_previous(self.counter) if freeze_counter else self.counter
        msg = tester_frame(Mode(MODES[a.mode]) if a.mode else None, a.reset_adaptation, counter,
                           self.freshness.take(), self.key)  # fmt: skip
        if not freeze_counter:
            self.counter = counter_next(self.counter)
        self.sent += 1
        return msg

    def sync(self, published_low_bits: int) -> None:
        """Move the freshness past the ECU's published last accepted value (EcuStatus.FreshnessLatest)."""
        self.freshness.sync(published_low_bits)


def sil_commands(actions: Sequence[TesterAction], period_s: float) -> Callable[[int, Controller], None]:
    """The same actions as a ``commands`` hook of :func:`frac.simulate.simulate` (for a SIL twin of a HIL run).

    The controller must have ``set_mode`` and ``reset_adaptation`` (``frac-fixed`` has both).
    """
    by_cycle = schedule(actions, period_s)

    def hook(k: int, ctrl: Controller) -> None:
        a = by_cycle.get(k)
        if a is None:
            return
        if a.mode is not None:
            ctrl.set_mode(a.mode)  # type: ignore[attr-defined]
        if a.reset_adaptation:
            ctrl.reset_adaptation()  # type: ignore[attr-defined]

    return hook
