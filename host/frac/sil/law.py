"""The law-only exports of libfrac_sil.so (firmware/ports/sil/frac_sil_law.c) and the ``frac-fixed`` Controller.

:class:`FixedFracController` runs the fixed-point C law behind the
:class:`~frac.controllers.base.Controller` interface: each period it quantises the float
measurements to the DBC's raw integers exactly as the CAN harness does
(:func:`frac.sil.quantise.quantise_sensors`), makes ONE C call for every car
(``frac_sil_step_batch``), passes the law's forces through the ECU's output stage
(``frac_sil_output_step_batch``: the slew limit, and the ramps that follow a mode change or an
adaptation reset, firmware/include/frac_output.h) and returns the actuator frame's integer newtons
as floats. The ECU runs the same ``frac_controller_step`` and the same output stage, so the same raw
frames and the same commands give the same integers. :meth:`FixedFracController.step_raw` is the
law alone (for comparisons with other implementations of the law).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from frac.calibration import Calibration
from frac.codegen.calibration_header import F
from frac.controllers.base import Controller
from frac.controllers.frac_law import MODES, resolve_mode
from frac.corners import N_CORNERS
from frac.sil.abi import SKIP_FIELDS, FracControllerStruct, FracCorner, FracOutputState
from frac.sil.library import CSignatures, SilError, SilLayoutError, SilLibrary, declare_functions, load_library
from frac.sil.params import make_params
from frac.sil.quantise import quantise_sensors

_P = ctypes.c_void_p
_SZ = ctypes.c_size_t

_LAW_SIGNATURES: CSignatures = {
    "frac_sil_init_batch": (ctypes.c_uint32, [_P, _SZ, _P]),
    "frac_sil_set_mode_batch": (ctypes.c_uint32, [_P, _SZ, ctypes.c_uint8]),
    "frac_sil_reset_batch": (None, [_P, _SZ]),
    "frac_sil_reset_adaptation_batch": (None, [_P, _SZ]),
    "frac_sil_step_batch": (ctypes.c_uint32, [_P, _SZ, _P, _P]),
    "frac_sil_inputs_from_raw": (None, [_P, _SZ, _P]),
    "frac_sil_fam_batch": (None, [_P, _P, _SZ, _P, _P]),
    "frac_sil_schedule_batch": (None, [_P, _P, _SZ, ctypes.c_int32, _P]),
    "frac_sil_params_check": (ctypes.c_uint32, [_P]),
    "frac_sil_output_init_batch": (None, [_P, _SZ]),
    "frac_sil_output_ramp_batch": (None, [_P, _SZ]),
    "frac_sil_output_step_batch": (None, [_P, _SZ, _P, _P]),
}


def law_library(library: Path | None = None) -> SilLibrary:
    """The loaded, layout-checked library with the law's batch entry points declared."""
    lib = load_library(library)
    declare_functions(
        lib.cdll, _LAW_SIGNATURES,
        lambda name: SilLayoutError(f"the C library does not export {name}() (frac_sil_law.c); rebuild it"),
    )  # fmt: skip
    return lib


#: corner diagnostics: field -> (output name, fraction bits)
_DIAG_FIELDS = {
    "sigma": ("sigma_m_s", F["FRAC_F_SIGMA"]),
    "lambda": ("lambda_per_s", F["FRAC_F_ACC"]),
    "kd": ("kd_n_s_per_m", F["FRAC_F_KD"]),
    "rho_d": ("rho_d_n", F["FRAC_F_N"]),
    "force_unsat": ("force_unsat_n", F["FRAC_F_KD"]),
    "z": ("schedule_input", F["FRAC_F_Z"]),
    "x_tilde": ("x_tilde_m", F["FRAC_F_XT"]),
    "x_tilde_dot": ("x_tilde_dot_m_s", F["FRAC_F_RATE"]),
    "xr_ddot": ("xr_ddot_m_s2", F["FRAC_F_ACC"]),
    "rho_hat": ("rho_hat", F["FRAC_F_SIGMA"]),
}
_STATE_FIELDS = {
    "q": ("q_m_s", F["FRAC_F_QV"]),
    "r": ("r_m", F["FRAC_F_DELTA"]),
    "b": ("b_m_s", F["FRAC_F_RATE"]),
    "rho_hat": ("rho_hat", F["FRAC_F_SIGMA"]),
    "s_int": ("sigma_integral_m", F["FRAC_F_SIGMA"]),
}


def _corner_diagnostics(corners: np.ndarray) -> dict[str, np.ndarray]:
    """The physical diagnostics of structured ``frac_corner`` records (any leading shape)."""
    return {name: corners[field] * 2.0**-bits for field, (name, bits) in _DIAG_FIELDS.items()}


class FixedFracController(Controller):
    """The fixed-point C law (SIL) behind the Controller interface; ``mode`` as :class:`FracController`."""

    name = "frac-fixed"

    def __init__(self, cal: Calibration, n_cars: int = 1, mode: str = "fuzzy", library: Path | None = None) -> None:
        super().__init__(n_cars)
        self.lib = law_library(library)
        self.params = make_params(cal)
        status = self.lib.cdll.frac_sil_params_check(self.params.address)
        if status != 0:
            raise SilError(f"the C law refused the parameters of {cal.source or 'the calibration'} (0x{status:x})")
        self._ctrls = (FracControllerStruct * self.n_cars)()
        self._ctrl_ptr = ctypes.addressof(self._ctrls)
        self._view = np.frombuffer(memoryview(self._ctrls), dtype=np.dtype(FracControllerStruct))
        self._corners = self._view["corner"]  # structured (n_cars, 4)
        self._raw = np.zeros((self.n_cars, N_CORNERS, 3), dtype=np.int16)
        self._force_raw = np.zeros((self.n_cars, N_CORNERS), dtype=np.int16)
        self._command = np.zeros((self.n_cars, N_CORNERS), dtype=np.int16)
        self._raw_ptr = self._raw.ctypes.data
        self._force_ptr = self._force_raw.ctypes.data
        self._command_ptr = self._command.ctypes.data
        self._outputs = (FracOutputState * (self.n_cars * N_CORNERS))()
        self._outputs_ptr = ctypes.addressof(self._outputs)
        self.lib.cdll.frac_sil_init_batch(self._ctrl_ptr, self.n_cars, self.params.address)
        self.lib.cdll.frac_sil_output_init_batch(self._outputs_ptr, self.n_cars * N_CORNERS)
        self.mode = ""
        self.set_mode(mode)

    @property
    def address(self) -> int:
        """Address of the ``frac_controller[n_cars]`` array (for direct calls of the ``frac_sil_*`` functions)."""
        return self._ctrl_ptr

    def set_mode(self, mode: str) -> None:
        """``"passive"``, ``"constant-gains"`` or ``"fuzzy"``; states are kept, the forces ramp to the new mode's
        (as the ECU does on an authenticated TesterCmd)."""
        mode = resolve_mode(mode)
        if self.mode and mode != self.mode:
            self.lib.cdll.frac_sil_output_ramp_batch(self._outputs_ptr, self.n_cars * N_CORNERS)
        self.lib.cdll.frac_sil_set_mode_batch(self._ctrl_ptr, self.n_cars, MODES[mode])
        self.mode = mode

    def reset_adaptation(self) -> None:
        """Tester command "reset adaptation": ρ̂ back to ρ̂(0), ∫|σ|dt to 0; filters kept; the forces ramp."""
        self.lib.cdll.frac_sil_reset_adaptation_batch(self._ctrl_ptr, self.n_cars)
        self.lib.cdll.frac_sil_output_ramp_batch(self._outputs_ptr, self.n_cars * N_CORNERS)

    def reset(self) -> None:
        self.lib.cdll.frac_sil_reset_batch(self._ctrl_ptr, self.n_cars)
        self.lib.cdll.frac_sil_output_init_batch(self._outputs_ptr, self.n_cars * N_CORNERS)

    def step_raw(self, raw: np.ndarray) -> np.ndarray:
        """One period of the LAW ALONE from DBC raw integers ``(n_cars, 4, 3)`` (no output stage); returns its
        newtons, int16 ``(n_cars, 4)``."""
        self._raw[...] = raw
        self.lib.cdll.frac_sil_step_batch(self._ctrl_ptr, self.n_cars, self._raw_ptr, self._force_ptr)
        return self._force_raw.copy()

    def step(
        self, deflection_m: np.ndarray, deflection_rate_m_s: np.ndarray, upper_velocity_m_s: np.ndarray
    ) -> np.ndarray:
        self._check_shape(deflection_m, deflection_rate_m_s, upper_velocity_m_s)
        self._raw[...] = quantise_sensors(deflection_m, deflection_rate_m_s, upper_velocity_m_s)
        self.lib.cdll.frac_sil_step_batch(self._ctrl_ptr, self.n_cars, self._raw_ptr, self._force_ptr)
        self.lib.cdll.frac_sil_output_step_batch(
            self._outputs_ptr, self.n_cars * N_CORNERS, self._force_ptr, self._command_ptr
        )
        return self._command.astype(np.float64)

    def diagnostics(self) -> dict[str, np.ndarray]:
        """σ, λ, K_D, ρ̂_d, unsaturated force, z, x̃, x̃̇, ẍ_r (last step) and ρ̂, each ``(n_cars, 4)``, physical units."""
        return _corner_diagnostics(self._corners)

    def struct_bytes(self) -> np.ndarray:
        """The ``frac_controller[n_cars]`` array as live bytes (uint8 view; a compiled loop copies it per step)."""
        return np.frombuffer(memoryview(self._ctrls).cast("B"), dtype=np.uint8)

    def output_bytes(self) -> np.ndarray:
        """The output stages (``frac_output_state[n_cars * 4]``) as live bytes, for a compiled loop's
        ``frac_sil_output_step_batch`` calls."""
        return np.frombuffer(memoryview(self._outputs).cast("B"), dtype=np.uint8)

    def decode_struct_bytes(self, recorded: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`diagnostics` of every recorded step: ``recorded`` (K, nbytes) copies of :meth:`struct_bytes`."""
        steps = recorded.view(np.dtype(FracControllerStruct)).reshape(recorded.shape[0], self.n_cars)
        return _corner_diagnostics(steps["corner"])

    def states(self) -> dict[str, np.ndarray]:
        """Filter states q (m/s), r (m), ρ̂ and S = ∫|σ|dt (m), each ``(n_cars, 4)``."""
        c = self._corners
        return {name: c[field] * 2.0**-bits for field, (name, bits) in _STATE_FIELDS.items()}

    def raw_states(self) -> dict[str, np.ndarray]:
        """The integer corner fields (copies), keyed by C field name, each ``(n_cars, 4)``."""
        c = self._corners
        return {name: np.array(c[name]) for name, *_ in FracCorner._fields_ if name not in SKIP_FIELDS}

    def status(self) -> np.ndarray:
        """Sticky status word per corner, OR-ed with the controller's, uint32 ``(n_cars, 4)``."""
        return self._corners["status"] | self._view["status"][:, None]

    def clear_status(self) -> None:
        self._corners["status"] = 0
        self._view["status"] = 0
