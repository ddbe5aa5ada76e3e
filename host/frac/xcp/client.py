"""An XCP master session with the FRAC ECU, on pyxcp: unlock, read/write characteristics by name, DAQ.

:class:`XcpSession` opens pyxcp's CAN FD transport (any python-can interface, or an already open
``can.BusABC``), connects, unlocks both resources with the AES-128-CMAC seed & key of the ECU
(docs/xcp.md section 11) and speaks in the names of the A2L file (:mod:`frac.xcp.layout`).
pyxcp quirks handled here (docs/xcp.md section 9): ``fetch`` instead of ``upload`` (padding),
pyxcp's error handler disabled so that an XCP error is an :class:`XcpError` with one line,
seeds kept at 16 bytes. Every failure is an :class:`XcpError`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import struct
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import can
import numpy as np
from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

from frac.xcp import layout
from frac.xcp.frames import xcp_ids

KEY_ENV_VAR = "FRAC_XCP_KEY"
KEY_DOMAIN = 0x4B  # 'K': key = CMAC_K('K' | resource | seed), frac_ecu_xcp.c
SET_CAL_PAGE_ECU = 0x01
SET_CAL_PAGE_XCP = 0x02
PAGE_WORKING, PAGE_REFERENCE = 0, 1
_STRUCT = {"SLONG": "<i", "ULONG": "<I", "A_INT64": "<q", "SWORD": "<h", "UWORD": "<H", "UBYTE": "<B", "SBYTE": "<b"}
_PYXCP_TYPE = {"SLONG": "I32", "ULONG": "U32", "SWORD": "I16", "UWORD": "U16", "UBYTE": "U8", "SBYTE": "I8"}


class XcpError(ValueError):
    """An XCP session failed or refused something; the message is one line."""


def ecu_key(key: bytes, resource: int, seed: bytes) -> bytes:
    """The key the ECU expects for ``seed``: AES-128-CMAC of ``'K' | resource | seed`` under the calibration key."""
    mac = CMAC(algorithms.AES(key))
    mac.update(bytes([KEY_DOMAIN, resource]) + bytes(seed))
    return mac.finalize()


def parse_key(text: str, where: str) -> bytes:
    """A 16-byte calibration key from 32 hex digits (spaces and a 0x prefix allowed)."""
    digits = "".join(text.split()).removeprefix("0x")
    try:
        key = bytes.fromhex(digits)
    except ValueError:
        key = b""
    if len(key) != 16:
        raise XcpError(f"{where}: the calibration key must be 32 hex digits (16 bytes)")
    return key


def load_key(path: Path | None) -> bytes:
    """The calibration key from a key file, else from the environment variable FRAC_XCP_KEY."""
    if path is not None:
        try:
            return parse_key(path.read_text(encoding="ascii", errors="replace"), str(path))
        except OSError as exc:
            raise XcpError(f"cannot read the key file {path}: {exc.strerror}") from None
    env = os.environ.get(KEY_ENV_VAR)
    if env:
        return parse_key(env, KEY_ENV_VAR)
    raise XcpError(f"no calibration key: pass --key-file or set {KEY_ENV_VAR} (32 hex digits)")


def encode(c: layout.Characteristic, values: Sequence[float]) -> bytes:
    """Physical values -> the characteristic's bytes; XcpError naming the element outside the A2L limits."""
    if len(values) != c.count:
        raise XcpError(f"{c.name} has {c.count} element(s), got {len(values)} value(s)")
    if not c.writable:
        raise XcpError(f"{c.name} is read-only (derived or structural; docs/xcp.md section 11)")
    out = b""
    for i, v in enumerate(values):
        raw = round(float(v) * 2**c.frac_bits / c.quantum) * c.quantum
        if not c.raw_min <= raw <= c.raw_max:
            lo, hi = c.raw_min / 2**c.frac_bits, c.raw_max / 2**c.frac_bits
            raise XcpError(f"{c.name}[{i}] = {v:g} {c.unit} is outside its limits [{lo:g}, {hi:g}]".replace(" ]", "]"))
        out += struct.pack(_STRUCT[c.datatype], raw)
    return out


def decode(c: layout.Characteristic, data: bytes) -> list[float]:
    fmt = _STRUCT[c.datatype]
    return [struct.unpack_from(fmt, data, i * c.size)[0] / 2**c.frac_bits for i in range(c.count)]


@dataclass
class XcpTarget:
    """Where the ECU is: a python-can interface and channel, or an open bus (``bus``)."""

    interface: str = "socketcan"
    channel: str = "vcan0"
    bus: can.BusABC | None = None
    timeout_s: float = 1.0
    key: bytes = b""


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


@dataclass
class DaqRecording:
    """Samples of one DAQ list: ECU timestamps (µs) and one column per signal (physical units)."""

    signals: list[layout.Signal]
    timestamps_us: np.ndarray
    values: np.ndarray  # (n, len(signals)) float64
    raw: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0), dtype=np.int64))


class XcpSession:
    """A connected, unlocked XCP session (use as a context manager)."""

    def __init__(self, target: XcpTarget) -> None:
        self.target = target
        self.master: Any = None
        self._policy: Any = None

    # ------------------------------------------------------------------ connection
    def __enter__(self) -> XcpSession:
        from pyxcp.config import create_application_from_config
        from pyxcp.master import Master

        request, response = xcp_ids()
        key = self.target.key
        can_cfg: dict[str, Any] = {"fd": True, "can_id_master": request, "can_id_slave": response,
                                   "timeout": self.target.timeout_s}  # fmt: skip
        if self.target.bus is None:
            can_cfg.update(interface=self.target.interface, channel=self.target.channel)
        app = create_application_from_config({
            "Transport": {"CAN": can_cfg},
            "General": {"disable_error_handling": True,
                        "seed_n_key_function": lambda resource, seed: ecu_key(key, resource, bytes(seed))},
        })  # fmt: skip
        for name in ("pyxcp", "pyxcp.master", "pyxcp.transport"):
            logging.getLogger(name).setLevel(logging.ERROR)
        with _PyxcpErrors("opening the XCP transport"):
            self.master = Master("can", config=app, policy=self._policy,
                                 transport_layer_interface=self.target.bus)  # fmt: skip
            self.master.__enter__()
        try:
            with _PyxcpErrors("CONNECT"):
                self.master.connect()
                self.master.getCommModeInfo()  # pyxcp's push() needs the block-mode properties it reads
            with _PyxcpErrors("unlocking (GET_SEED/UNLOCK)"):
                self.master.cond_unlock()
        except XcpError:
            self.close(disconnect=False)  # a wrong key already closed the session (ASAM): nothing would answer
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self, disconnect: bool = True) -> None:
        if self.master is None:
            return
        with contextlib.suppress(BaseException):  # the session is going anyway
            if disconnect:
                self.master.disconnect()
        with contextlib.suppress(BaseException):
            self.master.__exit__(None, None, None)
        self.master = None

    # ------------------------------------------------------------------ memory
    def upload(self, address: int, length: int) -> bytes:
        with _PyxcpErrors(f"reading {length} B at 0x{address:X}"):
            self.master.setMta(address)
            return bytes(self.master.fetch(length))

    def download(self, address: int, data: bytes) -> None:
        with _PyxcpErrors(f"writing {len(data)} B at 0x{address:X}"):
            self.master.push(address, 0, data)  # consecutive DOWNLOADs of MAX_CTO - 2 bytes (no block mode)

    def checksum(self, address: int, length: int) -> int:
        """BUILD_CHECKSUM (XCP_CRC_16_CITT) of ``length`` bytes at ``address``."""
        with _PyxcpErrors(f"BUILD_CHECKSUM of {length} B at 0x{address:X}"):
            self.master.setMta(address)
            return int(self.master.buildChecksum(length).checksum)

    def read(self, name: str) -> list[float]:
        c = _characteristic(name)
        return decode(c, self.upload(c.address, c.size * c.count))

    def write(self, name: str, values: Sequence[float]) -> None:
        """Write a characteristic: one DOWNLOAD (scalars, per-corner arrays: atomic), or for a FAM curve the
        page protocol (law on the reference page, write the working page, switch back: the ECU validates)."""
        c = _characteristic(name)
        data = encode(c, values)
        if not c.is_curve:
            self.download(c.address, data)
            return
        previous = self.upload(c.address, len(data))
        self.set_ecu_page(PAGE_REFERENCE)
        try:
            self.download(c.address, data)
        except XcpError:
            self.download(c.address, previous)  # never leave a half-written curve on the working page
            self.set_ecu_page(PAGE_WORKING)
            raise
        self.set_ecu_page(PAGE_WORKING)  # the ECU validates the whole working page before it switches

    def set_ecu_page(self, page: int) -> None:
        with _PyxcpErrors(f"SET_CAL_PAGE (ECU -> page {page})"):
            self.master.setCalPage(SET_CAL_PAGE_ECU, 0, page)

    def revert(self) -> None:
        """COPY_CAL_PAGE reference -> working: every characteristic back to the flash values, at one step boundary."""
        with _PyxcpErrors("COPY_CAL_PAGE"):
            self.master.copyCalPage(0, PAGE_REFERENCE, 0, PAGE_WORKING)

    def store(self, timeout_s: float = 5.0) -> None:
        """SET_REQUEST STORE_CAL_REQ, then wait until the ECU reports the page written to NVM."""
        import time

        with _PyxcpErrors("SET_REQUEST STORE_CAL_REQ"):
            self.master.setRequest(0x01, 0)
            deadline = time.monotonic() + timeout_s
            while self.master.getStatus().sessionStatus.storeCalRequest:
                if time.monotonic() > deadline:
                    raise XcpError(f"the ECU did not finish STORE_CAL_REQ within {timeout_s:g} s")
                time.sleep(0.01)

    # ------------------------------------------------------------------ DAQ
    def start_daq(self, signals: Sequence[layout.Signal], prescaler: int = 1) -> Callable[[], DaqRecording]:
        """Start one DAQ list on the control-step event; returns ``stop()`` that ends it and gives the samples."""
        from pyxcp.daq_stim import DaqList

        for s in signals:
            if s.datatype not in _PYXCP_TYPE:
                raise XcpError(f"{s.name}: type {s.datatype} cannot be measured")
        daq = DaqList(name="frac", event_num=0, stim=False, enable_timestamps=True,
                      measurements=[(s.name, s.address, 0, _PYXCP_TYPE[s.datatype]) for s in signals],
                      priority=0, prescaler=prescaler)  # fmt: skip
        collector = _Collector([daq])
        collector.xcp_master = self.master
        self.master.transport.policy = collector
        with _PyxcpErrors("setting up DAQ"):
            collector.setup()
            collector.start()

        def stop() -> DaqRecording:
            with _PyxcpErrors("stopping DAQ"):
                collector.stop()
            return collector.recording(list(signals))

        return stop


class _Collector:
    """pyxcp online policy that keeps every decoded DAQ sample (built lazily: pyxcp's C++ base class)."""

    def __new__(cls, daq_lists: list[Any]) -> Any:  # type: ignore[misc]
        from pyxcp.daq_stim import DaqOnlinePolicy

        class Collector(DaqOnlinePolicy):  # type: ignore[misc, valid-type]
            def __init__(self, lists: list[Any]) -> None:
                super().__init__(lists, logger=logging.getLogger("frac.xcp"))
                self.pid_off = False  # pyxcp 0.29.20 sets it only when it picks the logger itself
                self.rows: list[tuple[int, list[int]]] = []
                self.lock = threading.Lock()

            def initialize(self) -> None:
                pass

            def finalize(self) -> None:
                pass

            def on_daq_list(self, daq_list: int, timestamp0: int, timestamp1: int, payload: list[int]) -> None:
                with self.lock:
                    self.rows.append((int(timestamp1), list(payload)))

            def recording(self, signals: list[layout.Signal]) -> DaqRecording:
                with self.lock:
                    rows = list(self.rows)
                ts = np.array([r[0] for r in rows], dtype=np.int64) // 1000  # pyxcp gives ns
                order = [h[0] for h in self.daq_lists[0].headers]  # pyxcp's packing order of the payload
                column = [order.index(s.name) for s in signals]
                raw = np.array([r[1] for r in rows], dtype=np.int64).reshape(len(rows), len(order))[:, column]
                factors = np.array([s.factor for s in signals])
                return DaqRecording(signals, ts, raw * factors, raw)

        return Collector(daq_lists)


def _characteristic(name: str) -> layout.Characteristic:
    try:
        return layout.characteristic(name)
    except KeyError:
        known = ", ".join(c.name for c in layout.CHARACTERISTICS if c.writable)
        raise XcpError(f"no characteristic {name!r} in the A2L (writable ones: {known})") from None


def signal_by_name(name: str) -> layout.Signal:
    for s in layout.signals():
        if s.name == name:
            return s
    raise XcpError(f"no measurement {name!r} in the A2L (e.g. sigma_FL, kd_RR, force_cmd_FL, cycle_counter)")


class _PyxcpErrors:
    """Turn whatever pyxcp raises (XcpResponseError, XcpTimeoutError, SystemExit, can errors) into one XcpError."""

    def __init__(self, what: str) -> None:
        self.what = what

    def __enter__(self) -> None:
        return None

    def __exit__(self, et: type[BaseException] | None, exc: BaseException | None, tb: object) -> Literal[False]:
        if exc is None or isinstance(exc, (XcpError, KeyboardInterrupt)):
            return False
        raise XcpError(f"{self.what}: {_one_line(exc)}") from None
