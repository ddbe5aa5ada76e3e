"""Opening the HIL bus (python-can ``virtual`` or ``socketcan``, CAN FD) and logging all its traffic.

``virtual`` is python-can's in-process bus: every ``Bus`` object on the same channel name
receives what the others send, synchronously in the sender's thread. ``socketcan`` is a
kernel interface (``vcan0``, a real ``can0``); it must be CAN FD (mtu 72) and up.

:class:`BusLog` writes every frame the harness sends (``T``) and receives (``R``) through
python-can's writers: candump ``.log`` (read by can-utils and ``cantools decode``), Vector
``.asc`` or ``.blf``.
"""

from __future__ import annotations

import contextlib
import errno
from pathlib import Path

import can

from frac.hil.errors import BusError
from frac.results_dir import atomic_output

INTERFACES = ("virtual", "socketcan")
LOG_FORMATS = ("log", "asc", "blf")
CANFD_MTU = 72
IFF_UP = 0x1
VCAN_HELP = "sudo modprobe vcan; sudo ip link add dev {ch} type vcan; sudo ip link set {ch} mtu 72 up"


def check_socketcan_interface(channel: str, sys_class_net: Path = Path("/sys/class/net")) -> None:
    """Raise :class:`BusError` unless ``channel`` exists, is CAN FD (mtu 72) and is up."""
    dev = sys_class_net / channel
    if not dev.exists():
        raise BusError(f"no CAN interface {channel!r} on this machine; create one: {VCAN_HELP.format(ch=channel)}")
    try:
        mtu = int((dev / "mtu").read_text().strip())
        flags = int((dev / "flags").read_text().strip(), 16)
    except (OSError, ValueError):
        return  # cannot tell: let the socket decide
    if mtu != CANFD_MTU:
        raise BusError(f"{channel} is not CAN FD (mtu {mtu}); the contract's frames need: sudo ip link set {channel} "
                       f"mtu {CANFD_MTU}")  # fmt: skip
    if not flags & IFF_UP:
        raise BusError(f"{channel} is down: sudo ip link set {channel} up")


def open_bus(interface: str, channel: str) -> can.BusABC:
    """A CAN FD bus on ``interface`` (``virtual`` or ``socketcan``) and ``channel``; one-line errors."""
    if interface not in INTERFACES:
        raise BusError(f"unknown interface {interface!r}; choose one of {', '.join(INTERFACES)}")
    if not channel:
        raise BusError("empty channel name")
    try:
        if interface == "socketcan":
            bus = can.Bus(interface="socketcan", channel=channel, fd=True)
        else:
            bus = can.Bus(interface="virtual", channel=channel, fd=True, receive_own_messages=False)
    except OSError as exc:
        if exc.errno == errno.EAFNOSUPPORT:
            raise BusError(
                "this kernel has no SocketCAN (CONFIG_CAN): use --interface virtual, or run inside "
                "tests/hil/run-vcan.sh (boots a VM with vcan)"
            ) from None
        if exc.errno in (errno.ENODEV, errno.ENXIO):
            raise BusError(f"no CAN interface {channel!r}: {VCAN_HELP.format(ch=channel)}") from None
        raise BusError(f"cannot open {interface} channel {channel}: {exc.strerror or exc}") from None
    except (can.CanError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BusError(f"cannot open {interface} channel {channel}: {first}") from None
    if interface == "socketcan":
        try:
            check_socketcan_interface(channel)
        except BusError:
            bus.shutdown()
            raise
    return bus


class BusLog:
    """All bus traffic seen by the harness, through a python-can writer chosen by ``fmt``.

    ``write(msg, timestamp, is_rx)`` sets the frame's timestamp (lockstep runs pass simulated
    time, real-time runs the wall clock), channel and direction, then writes it; the caller
    passes non-decreasing timestamps (:meth:`frac.hil.plant_node.PlantNode._log`). The log is
    written under a temporary name and renamed to ``path`` by ``close()``
    (:func:`frac.results_dir.atomic_output`), which flushes and is safe to call twice.
    """

    def __init__(self, path: Path, fmt: str, channel: str) -> None:
        if fmt not in LOG_FORMATS:
            raise BusError(f"unknown log format {fmt!r}; choose one of {', '.join(LOG_FORMATS)}")
        self.path = path.with_suffix(f".{fmt}")
        self.channel = channel
        self.frames = 0
        self._output = contextlib.ExitStack()
        try:
            tmp = self._output.enter_context(atomic_output(self.path))
            self._writer: can.Listener | None = can.Logger(str(tmp))
        except OSError as exc:
            self._output.close()
            raise BusError(f"cannot write bus log {self.path}: {exc.strerror or exc}") from None

    def write(self, msg: can.Message, timestamp: float, is_rx: bool) -> None:
        if self._writer is None:
            return
        msg.timestamp = timestamp
        msg.channel = self.channel
        msg.is_rx = is_rx
        self._writer.on_message_received(msg)
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.stop()
            finally:
                self._output.close()  # fsync and rename into place
