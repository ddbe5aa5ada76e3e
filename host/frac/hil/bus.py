"""Opening the HIL bus (any python-can interface, CAN FD) and logging all its traffic.

``virtual`` is python-can's in-process bus: every ``Bus`` object on the same channel name
receives what the others send, synchronously in the sender's thread. ``socketcan`` is a
kernel interface (``vcan0``, a real ``can0``); it must be CAN FD (mtu 72) and up. Every other
interface python-can knows (``pcan``, ``kvaser``, ``vector``, ``gs_usb``, ``slcan``, ...) is opened
with :class:`BusOptions` (bit rates, interface keywords); ``config`` takes interface, channel
and bit rates from python-can's own configuration (``~/.canrc``, ``$CAN_INTERFACE``, ...).

:class:`BusLog` writes every frame the harness sends (``T``) and receives (``R``) through
python-can's writers: candump ``.log`` (read by can-utils and ``cantools decode``), Vector
``.asc`` or ``.blf``.
"""

from __future__ import annotations

import contextlib
import errno
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import can.util

from frac.hil.errors import BusError
from frac.results_dir import atomic_output

FROM_CONFIG = "config"  # --interface config: python-can's configuration files and environment
INTERFACES = ("virtual", "socketcan", FROM_CONFIG, *sorted(set(can.VALID_INTERFACES) - {"virtual", "socketcan"}))
LOG_FORMATS = ("log", "asc", "blf", "mf4")  # mf4: python-can's MF4Writer, needs asammdf (pip install frac[mf4])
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


@dataclass(frozen=True)
class BusOptions:
    """What python-can needs besides interface and channel to open an adapter (``can.Bus`` keywords).

    ``bitrate``/``data_bitrate``: arbitration and data phase, bit/s (None: the adapter's or the
    configuration's). ``kwargs``: interface-specific keywords (``--bus-kwargs app_name=X serial=1``),
    values cast by python-can's own rule (``can.util.cast_from_string``).
    """

    bitrate: int | None = None
    data_bitrate: int | None = None
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def bus_kwargs(self) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.kwargs)
        if self.bitrate is not None:
            out["bitrate"] = self.bitrate
        if self.data_bitrate is not None:
            out["data_bitrate"] = self.data_bitrate
        return out

    def describe(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.bus_kwargs().items())


def parse_bus_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    """``KEY=VALUE`` strings to ``can.Bus`` keywords (python-can's casting: ints, floats, booleans)."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise BusError(f"--bus-kwargs takes KEY=VALUE, got {item!r}")
        out[key.strip().replace("-", "_")] = can.util.cast_from_string(value.strip())
    return out


def open_bus(interface: str, channel: str, options: BusOptions | None = None) -> can.BusABC:
    """A CAN FD bus on ``interface`` (any python-can interface, or ``config``) and ``channel``; one-line errors."""
    if interface not in INTERFACES:
        raise BusError(f"unknown interface {interface!r}; python-can knows: {', '.join(INTERFACES)}")
    if not channel and interface != FROM_CONFIG:
        raise BusError("empty channel name")
    extra = (options or BusOptions()).bus_kwargs()
    try:
        if interface == "socketcan":
            bus = can.Bus(interface="socketcan", channel=channel, fd=True, **extra)
        elif interface == "virtual":
            bus = can.Bus(interface="virtual", channel=channel, fd=True, receive_own_messages=False, **extra)
        elif interface == FROM_CONFIG:  # interface, channel, bit rates from ~/.canrc / $CAN_* (python-can)
            bus = can.Bus(channel=channel or None, fd=True, **extra)
        else:
            bus = can.Bus(interface=interface, channel=channel, fd=True, **extra)
    except OSError as exc:
        if exc.errno == errno.EAFNOSUPPORT:
            raise BusError(
                "this kernel has no SocketCAN (CONFIG_CAN): use --interface virtual, or run inside "
                "tests/hil/run-vcan.sh (boots a VM with vcan)"
            ) from None
        if exc.errno in (errno.ENODEV, errno.ENXIO):
            raise BusError(f"no CAN interface {channel!r}: {VCAN_HELP.format(ch=channel)}") from None
        raise BusError(f"cannot open {interface} channel {channel}: {exc.strerror or exc}") from None
    except Exception as exc:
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

    ``write(msg, timestamp, is_rx)`` sets the frame's timestamp (lockstep runs pass
    ``start_us`` + simulated time, real-time runs the wall clock), channel and direction, then
    writes it; the caller passes non-decreasing timestamps (:meth:`frac.hil.plant_node.PlantNode._log`).
    ``start_us`` is the wall clock when the log was opened (whole microseconds since the epoch), so
    ASC/BLF/MF4 headers carry the real date and can-utils' ``log2asc`` sees absolute times. The log is
    written under a temporary name and renamed to ``path`` by ``close()``
    (:func:`frac.results_dir.atomic_output`), which flushes and is safe to call twice.
    """

    def __init__(self, path: Path, fmt: str, channel: str, start_s: float | None = None) -> None:
        if fmt not in LOG_FORMATS:
            raise BusError(f"unknown log format {fmt!r}; choose one of {', '.join(LOG_FORMATS)}")
        if fmt == "mf4":
            try:
                import asammdf  # noqa: F401 - python-can's MF4Writer imports it
            except ImportError:
                raise BusError("--log-format mf4 needs asammdf: pip install 'frac[mf4]' (or asammdf)") from None
        self.path = path.with_suffix(f".{fmt}")
        self.channel = channel
        self.frames = 0
        # lockstep stamps count from here; a fixed start_s makes two runs' logs byte-identical
        self.start_us = round((time.time() if start_s is None else start_s) * 1e6)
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
