"""Replay a recorded bus log into the ECU and compare its commands with the recorded ones.

The regression test after a calibration or firmware change: take a bus log of a run (``frac hil``
writes one; a log from a car or bench works too), hand every frame the ECU would receive (sensor
and tester frames, error frames: :func:`frac.hil.frames.ecu_port_accepts`) to the ECU application in
recorded order, and compare what it sends (``ActuatorCmd``, ``EcuStatus``, ``EcuRhoHat``,
``EcuRhoHatD``: the DBC's ECU messages) frame by frame with the frames the log holds from the ECU.

The ECU is the C application in this process (:class:`~frac.sil.ecu.InProcessEcu`, the code of
``frac-ecu``) with the calibration's law parameters. Its control step runs on its own tick (issue
10): a log of a lockstep bench holds the bench's ``TestClock`` frames, and the replay runs them
through the same virtual-clock port as the bench (:class:`~frac.hil.virtual_clock.VirtualClockPort`),
so the replay is bit-exact. A log without TestClock (a car, a real-time run) gets the tick every
control period of the log's time since the first frame; with ``clock="cycle"`` (the default) a
frame's time is rounded down to the start of its control period.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from frac.can_contract import ACTUATOR_MESSAGE, CanContractError, decode_actuator_frame, load_database
from frac.hil.frames import ecu_port_accepts
from frac.hil.virtual_clock import VirtualClockPort, is_test_clock
from frac.sil.ecu import InProcessEcu
from frac.sil.params import ParamsBlock

CLOCKS = ("cycle", "frame")
READABLE_SUFFIXES = (".log", ".asc", ".blf", ".mf4", ".csv", ".trc")


class ReplayError(ValueError):
    """A log that cannot be replayed (missing, unreadable, no ECU input); one line."""


@dataclass
class ReplayResult:
    """What the replayed ECU sent against what the log holds from the ECU."""

    log: str
    input_frames: int
    recorded: dict[str, int]  # ECU frames in the log, per message
    replayed: dict[str, int]  # ECU frames the replay produced, per message
    mismatched: dict[str, int]  # frames whose payload differs, per message (compared in order)
    max_force_difference_n: float
    first_mismatch: str | None
    ecu_counters: dict[str, int] = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        return self.recorded == self.replayed and not any(self.mismatched.values())

    def as_dict(self) -> dict[str, Any]:
        return {
            "log": self.log,
            "input_frames": self.input_frames,
            "recorded": self.recorded,
            "replayed": self.replayed,
            "mismatched": self.mismatched,
            "max_force_difference_n": self.max_force_difference_n,
            "first_mismatch": self.first_mismatch,
            "identical": self.identical,
            "ecu_counters": self.ecu_counters,
        }


def read_log(path: Path) -> list[can.Message]:
    """Every frame of a bus log python-can can read (``.log``, ``.asc``, ``.blf``, ``.mf4``, ...)."""
    if not path.is_file():
        raise ReplayError(f"bus log {path} not found")
    if path.suffix.lower() not in READABLE_SUFFIXES:
        known = ", ".join(READABLE_SUFFIXES)
        raise ReplayError(f"{path}: unknown log format {path.suffix!r}; python-can reads {known}")
    kwargs = {"relative_timestamp": False} if path.suffix.lower() == ".asc" else {}
    try:
        return list(can.LogReader(str(path), **kwargs))
    except Exception as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ReplayError(f"cannot read bus log {path}: {first}") from None


def ecu_message_names(dbc_path: Path | None = None) -> dict[int, str]:
    """Arbitration ID -> name of every message the DBC has the ECU send."""
    db = load_database(dbc_path)
    return {m.frame_id: m.name for m in db.messages if "ECU" in (m.senders or [])}


def replay(
    frames: Sequence[can.Message], params: ParamsBlock | None, period_s: float, *, clock: str = "cycle",
    log_name: str = "<frames>", ecu: InProcessEcu | None = None,
) -> ReplayResult:  # fmt: skip
    """Feed the ECU input of ``frames`` to a fresh ECU and compare its output with the recorded ECU frames."""
    if clock not in CLOCKS:
        raise ReplayError(f"unknown clock {clock!r}; choose one of {', '.join(CLOCKS)}")
    if not frames:
        raise ReplayError(f"{log_name} holds no frames")
    names = ecu_message_names()
    clocked = any(is_test_clock(m) for m in frames)
    inputs = [m for m in frames
              if (ecu_port_accepts(m) and m.arbitration_id not in names) or (clocked and is_test_clock(m))]  # fmt: skip
    if not inputs:
        raise ReplayError(f"{log_name} holds no frame the ECU receives (sensor, tester): nothing to replay")
    recorded = [m for m in frames if not m.is_error_frame and not m.is_extended_id and m.arbitration_id in names]
    t0 = frames[0].timestamp
    period_us = round(period_s * 1e6)
    engine = ecu if ecu is not None else InProcessEcu(params)
    produced: list[can.Message] = []
    if clocked:  # a lockstep bench's log: its TestClock frames run the steps, as on the bench
        port = VirtualClockPort(engine)
        for msg in inputs:
            port.feed(msg)
            produced.extend(engine.pop_tx(msg.timestamp))
        return _compare(log_name, len(inputs), recorded, produced, names, engine.counters())
    next_tick_us = period_us  # the ECU's own tick, one control period after power-on
    for msg in inputs:
        now_us = round((msg.timestamp - t0) * 1e6)
        if clock == "cycle":
            now_us -= now_us % period_us
        while now_us >= next_tick_us:
            engine.tick(next_tick_us)
            produced.extend(engine.pop_tx(msg.timestamp))
            next_tick_us += period_us
        engine.on_frame(msg, now_us)
        produced.extend(engine.pop_tx(msg.timestamp))
    return _compare(log_name, len(inputs), recorded, produced, names, engine.counters())


def _compare(
    log_name: str, n_inputs: int, recorded: Iterable[can.Message], produced: Iterable[can.Message],
    names: dict[int, str], counters: dict[str, int],
) -> ReplayResult:  # fmt: skip
    by_id_rec: dict[int, list[can.Message]] = {}
    by_id_out: dict[int, list[can.Message]] = {}
    for m in recorded:
        by_id_rec.setdefault(m.arbitration_id, []).append(m)
    for m in produced:
        by_id_out.setdefault(m.arbitration_id, []).append(m)
    mismatched: Counter[str] = Counter()
    first: str | None = None
    max_force = 0.0
    for fid, name in sorted(names.items()):
        rec, out = by_id_rec.get(fid, []), by_id_out.get(fid, [])
        for i, (a, b) in enumerate(zip(rec, out, strict=False)):
            if bytes(a.data) == bytes(b.data):
                continue
            mismatched[name] += 1
            if name == ACTUATOR_MESSAGE:
                try:
                    fa, fb = decode_actuator_frame(a.data).forces_n, decode_actuator_frame(b.data).forces_n
                    max_force = max(max_force, *(abs(x - y) for x, y in zip(fa, fb, strict=True)))
                except CanContractError:
                    pass
            if first is None:
                first = (f"{name} #{i} (log t={a.timestamp - (rec[0].timestamp if rec else 0):.6f} s): recorded "
                         f"{bytes(a.data).hex()}, replayed {bytes(b.data).hex()}")  # fmt: skip
        if first is None and len(rec) != len(out):
            first = f"{name}: {len(rec)} frames recorded, {len(out)} replayed"
    return ReplayResult(
        log=log_name, input_frames=n_inputs,
        recorded={names[f]: len(v) for f, v in sorted(by_id_rec.items())},
        replayed={names[f]: len(v) for f, v in sorted(by_id_out.items())},
        mismatched=dict(mismatched), max_force_difference_n=max_force, first_mismatch=first, ecu_counters=counters,
    )  # fmt: skip
