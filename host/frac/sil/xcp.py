"""The XCP slave of the in-process ECU: ``frac_sil_xcp_*`` of libfrac_sil.so (firmware/ports/sil/frac_sil_xcp.c).

:class:`InProcessXcp` binds the ECU's XCP binding (firmware/src/frac_ecu_xcp.c: calibration
pages, address map, seed & key with AES-128-CMAC, DAQ on the control step) to an
:class:`~frac.sil.ecu.InProcessEcu`. Once attached, the ECU's frames go through
:meth:`InProcessXcp.on_frame` (XCP request ID to the slave, the rest to the application) and
its XCP answers and DTOs come out of :meth:`pop_tx`. STORE_CAL_REQ is served by
:meth:`service_store`: the working page goes to an emulated NVM file (temporary name, then
rename), the host port's stand-in for flash, as the calibration image ``frac-ecu --cal-store``
writes (frac_ecu_xcp_nvm_image: header, page, CRC-32). Every :meth:`attach` is a power-on: a
stored image is loaded if the library finds it valid (:attr:`nvm_status` says what happened).
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path

import can

from frac.sil.ecu import MAX_PAYLOAD, InProcessEcu, InProcessEcuError, message_from_wire, wire_flags
from frac.sil.library import CSignatures, declare_functions
from frac.xcp import layout

ABI_VERSION = 2
KEY_BYTES = 16

_P = ctypes.c_void_p
_U32 = ctypes.c_uint32
_SIGNATURES: CSignatures = {
    "frac_sil_xcp_abi_version": (_U32, []),
    "frac_sil_xcp_size": (ctypes.c_size_t, []),
    "frac_sil_xcp_init": (ctypes.c_bool, [_P, _P, _P, ctypes.c_char_p, ctypes.c_char_p]),
    "frac_sil_xcp_on_frame": (None, [_P, _U32, _U32, ctypes.c_char_p, _U32, _U32]),
    "frac_sil_xcp_tick": (ctypes.c_bool, [_P, _U32]),
    "frac_sil_xcp_tx_pop": (ctypes.c_int32, [_P, _P, _P, _P]),
    "frac_sil_xcp_tx_overflow": (_U32, [_P]),
    "frac_sil_xcp_counter_count": (_U32, []),
    "frac_sil_xcp_counter_name": (ctypes.c_char_p, [_U32]),
    "frac_sil_xcp_counter_value": (_U32, [_P, _U32]),
    "frac_sil_xcp_store_pending": (ctypes.c_bool, [_P]),
    "frac_sil_xcp_store_done": (None, [_P]),
    "frac_sil_xcp_page_region": (_U32, [_P, _U32, _P, _U32]),
    "frac_sil_xcp_nvm_image": (_U32, [_P, _P, _U32]),
    "frac_sil_xcp_nvm_load": (ctypes.c_int32, [_P, ctypes.c_char_p, _U32]),
    "frac_sil_xcp_nvm_describe": (ctypes.c_char_p, [ctypes.c_int32]),
}
NVM_IMAGE_BYTES = 2232  # FRAC_ECU_XCP_NVM_BYTES: 16 B header + the page (layout.region_length of CAL, FAM_*) + CRC


class InProcessXcp:
    """The XCP slave of one :class:`InProcessEcu` (attach after every ECU restart: a restart is a power-on)."""

    def __init__(self, ecu: InProcessEcu, key: bytes, nvm_path: Path | None = None) -> None:
        if len(key) != KEY_BYTES:
            raise InProcessEcuError(f"the XCP calibration key must be {KEY_BYTES} bytes, got {len(key)}")
        self.ecu = ecu
        self._c = ecu._c
        declare_functions(
            self._c, _SIGNATURES,
            lambda name: InProcessEcuError(f"the SIL library does not export {name}() (frac_sil_xcp.c); rebuild it"),
        )  # fmt: skip
        if int(self._c.frac_sil_xcp_abi_version()) != ABI_VERSION:
            raise InProcessEcuError("frac_sil_xcp ABI version mismatch; rebuild the SIL library")
        size = int(self._c.frac_sil_xcp_size())
        self._mem = (ctypes.c_uint64 * ((size + 7) // 8))()
        self._ptr = ctypes.addressof(self._mem)
        self._key = bytes(key)
        self.nvm_path = nvm_path
        self.nvm_status = "no NVM file"
        self.stores = 0
        self._id = _U32()
        self._flags = _U32()
        self._data = (ctypes.c_uint8 * MAX_PAYLOAD)()
        self._pop_args = (self._ptr, ctypes.byref(self._id), ctypes.byref(self._flags), self._data)
        self.counter_names = tuple(
            self._c.frac_sil_xcp_counter_name(i).decode("ascii") for i in range(self._c.frac_sil_xcp_counter_count())
        )
        self.attach()

    def attach(self) -> None:
        """(Re)bind to the ECU as it is now: working page = its reference parameters, locked, disconnected."""
        params = self.ecu._params.address if self.ecu._params is not None else None
        if not self._c.frac_sil_xcp_init(self._ptr, self.ecu._ptr, params, self._key, os.urandom(16)):
            raise InProcessEcuError("the ECU's XCP binding refused to start (frac_ecu_xcp_init returned false)")
        if self.nvm_path is not None and self.nvm_path.is_file():
            image = self.nvm_path.read_bytes()
            verdict = int(self._c.frac_sil_xcp_nvm_load(self._ptr, image, len(image)))
            text = self._c.frac_sil_xcp_nvm_describe(verdict).decode("ascii")
            self.nvm_status = "stored page loaded" if verdict == 0 else f"stored page refused: {text}"

    def on_frame(self, msg: can.Message, now_us: int) -> None:
        """The ECU's receive path: XCP requests to the slave, other frames to the application (+ DAQ event)."""
        data = bytes(msg.data)
        self._c.frac_sil_xcp_on_frame(self._ptr, msg.arbitration_id, wire_flags(msg), data, len(data),
                                      now_us & 0xFFFFFFFF)  # fmt: skip

    def tick(self, now_us: int) -> bool:
        return bool(self._c.frac_sil_xcp_tick(self._ptr, now_us & 0xFFFFFFFF))

    def pop_tx(self, timestamp: float = 0.0) -> list[can.Message]:
        """XCP frames (responses, errors, DTOs) queued since the last call, oldest first."""
        out = []
        pop = self._c.frac_sil_xcp_tx_pop
        while (n := pop(*self._pop_args)) >= 0:
            out.append(message_from_wire(self._id.value, self._flags.value, bytes(self._data[:n]), timestamp))
        return out

    def counters(self) -> dict[str, int]:
        """The slave's counters (``xcp_*``) and the binding's, by name, plus ``tx_overflow``."""
        value = self._c.frac_sil_xcp_counter_value
        out = {name: int(value(self._ptr, i)) for i, name in enumerate(self.counter_names)}
        out["tx_overflow"] = int(self._c.frac_sil_xcp_tx_overflow(self._ptr))
        return out

    def nvm_image(self) -> bytes:
        """The working page as the calibration image of the NVM (header, CAL + FAM_LAMBDA + FAM_KD, CRC-32)."""
        buf = (ctypes.c_uint8 * NVM_IMAGE_BYTES)()
        n = int(self._c.frac_sil_xcp_nvm_image(self._ptr, buf, len(buf)))
        return bytes(buf[:n])

    def working_page(self) -> bytes:
        """The calibration working page: the CAL, FAM_LAMBDA, FAM_KD regions back to back."""
        out = b""
        for region in (layout.REGION_CAL, layout.REGION_FAM_LAMBDA, layout.REGION_FAM_KD):
            buf = (ctypes.c_uint8 * layout.region_length(region))()
            n = int(self._c.frac_sil_xcp_page_region(self._ptr, region, buf, len(buf)))
            out += bytes(buf[:n])
        return out

    def service_store(self) -> bool:
        """Serve a pending STORE_CAL_REQ: write the working page to the emulated NVM file; True if one was done."""
        if not self._c.frac_sil_xcp_store_pending(self._ptr):
            return False
        if self.nvm_path is not None:
            tmp = self.nvm_path.with_name(self.nvm_path.name + ".tmp")
            tmp.write_bytes(self.nvm_image())
            os.replace(tmp, self.nvm_path)
        self.stores += 1
        self._c.frac_sil_xcp_store_done(self._ptr)
        return True
