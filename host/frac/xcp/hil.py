"""XCP during a HIL run: the in-process ECU's XCP slave, a pyxcp session beside the plant, DAQ, actions.

:class:`XcpAttachment` is what ``frac hil --xcp-log`` and the tests hand to
:class:`~frac.hil.session.HilConfig` (``xcp=``). At the start of the run it gives the in-process
ECU its XCP slave (:class:`~frac.sil.xcp.InProcessXcp`), opens a pyxcp session on its own bus
instance of the same virtual channel, unlocks and starts one DAQ list on the control-step event.
The run itself stays lockstep and deterministic: the ECU is pumped by the plant, so DTOs go out
exactly once per step. An action scheduled for cycle k (e.g. a K_D change) runs *before* the
plant's frames of cycle k: the ECU node serves the bus from a thread for the duration of the
action, so the write takes effect from step k on. At the end the DAQ list is stopped and the
samples are in :attr:`recording`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import can

from frac.hil.errors import HilError
from frac.hil.inprocess_ecu import InProcessEcuNode
from frac.sil.xcp import InProcessXcp
from frac.xcp import layout
from frac.xcp.client import DaqRecording, XcpError, XcpSession, XcpTarget

#: what --xcp-log records by default: the law's per-corner diagnostics and the step counter
DEFAULT_SIGNALS = (
    "cycle_counter",
    *(f"{f}_{c}" for f in ("sigma", "lambda", "kd", "rho_hat", "force_cmd") for c in ("FL", "FR", "RL", "RR")),
)

Action = Callable[[XcpSession], None]


@dataclass
class XcpAttachment:
    key: bytes
    signals: Sequence[str] = DEFAULT_SIGNALS
    actions: dict[int, Action] = field(default_factory=dict)
    daq: bool = True
    nvm_path: Path | None = None
    recording: DaqRecording | None = None
    xcp: InProcessXcp | None = None
    session: XcpSession | None = None
    attached: bool = False
    _node: InProcessEcuNode | None = None
    _bus: can.BusABC | None = None
    _stop_daq: Callable[[], DaqRecording] | None = None
    errors: list[str] = field(default_factory=list)

    def _serving(self) -> Any:
        node = cast(InProcessEcuNode, self._node)

        class Serving:
            def __enter__(self) -> None:
                node.start_thread(poll_s=0.002)

            def __exit__(self, *exc: object) -> None:
                node.stop_thread()

        return Serving()

    def attach(self, node: InProcessEcuNode, plant: Any) -> None:
        """Give the ECU its slave, connect, unlock, start DAQ; schedule the actions on the plant's cycles."""
        from frac.xcp.client import signal_by_name

        try:
            signals = [signal_by_name(s) for s in self.signals]
        except XcpError as exc:
            raise HilError(str(exc)) from None
        self._node = node
        self.xcp = InProcessXcp(node.ecu, self.key, nvm_path=self.nvm_path)
        node.xcp = self.xcp
        self._bus = can.Bus(interface="virtual", channel=plant.channel, fd=True)
        self.attached = True
        try:
            with self._serving():
                self.session = XcpSession(XcpTarget(bus=self._bus, key=self.key)).__enter__()
                if self.daq and signals:
                    self._stop_daq = self.session.start_daq(signals)
        except XcpError as exc:
            raise HilError(f"XCP: {exc}") from None
        if self.actions:
            plant.on_cycle = self._on_cycle

    def _on_cycle(self, k: int) -> None:
        action = self.actions.get(k)
        if action is None or self.session is None:
            return
        try:
            with self._serving():
                action(self.session)
        except XcpError as exc:
            self.errors.append(f"cycle {k}: {exc}")

    def finish(self) -> None:
        """Stop DAQ (samples into :attr:`recording`), disconnect."""
        try:
            with self._serving():
                if self._stop_daq is not None:
                    self.recording = self._stop_daq()
                if self.session is not None:
                    self.session.close()
        except XcpError as exc:
            self.errors.append(f"end of run: {exc}")
        finally:
            if self._bus is not None:
                self._bus.shutdown()
            self.attached = False


def signal_list(names: Sequence[str]) -> list[layout.Signal]:
    from frac.xcp.client import signal_by_name

    return [signal_by_name(n) for n in names]
