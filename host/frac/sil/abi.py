"""What the binding assumes about the C library: ctypes mirrors of ``frac_law.h`` and the ABI table.

The library exports every constant, ``sizeof`` and ``offsetof`` it was built with
(``frac_abi_*`` in firmware/ports/sil/frac_sil_law.c). :func:`expected_abi` is the same table
computed from these mirrors and from the Python homes of each fact (the generator's formats, the
DBC's scaling, the law's modes); :func:`frac.sil.library.check_layout` compares the two at load.
"""

from __future__ import annotations

import ctypes

from frac.codegen.calibration_header import ABI_VERSION, FORCE_RAW_MAX_N, PARAMS_VERSION, F
from frac.codegen.fam_tables import FAM_INDEX_BITS, FAM_POINTS
from frac.controllers.frac_law import MODES
from frac.corners import N_CORNERS
from frac.sil.quantise import raw_conversion

STATUS_SATURATED = 1 << 0
STATUS_DIV_BY_ZERO = 1 << 1
STATUS_DOMAIN = 1 << 2
STATUS_FORCE_LIMITED = 1 << 8
STATUS_RHO_LIMITED = 1 << 9
STATUS_S_LIMITED = 1 << 10
STATUS_BAD_PARAMS = 1 << 11
STATUS_BAD_MODE = 1 << 12
#: the ECU's output stage (firmware/include/frac_output.h): largest force change per step, N, in normal
#: operation and while a ramp runs (docs/ecu.md, "Output stage")
OUTPUT_SLEW_N = 1000
OUTPUT_RAMP_N = 200

I32x4 = ctypes.c_int32 * N_CORNERS


class FracParams(ctypes.Structure):
    """``frac_params``."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("beta", ctypes.c_int32),
        ("beta_c", ctypes.c_int32),
        ("tau", ctypes.c_int32),
        ("inv_tau", ctypes.c_int32),
        ("sf1", ctypes.c_int32),
        ("constant_lambda", ctypes.c_int32),
        ("constant_kd", ctypes.c_int32),
        ("eps_d", ctypes.c_int32),
        ("inv_eps_d", ctypes.c_int32),
        ("inv_eps_p", ctypes.c_int32),
        ("period", ctypes.c_int32),
        ("t_alpha1", ctypes.c_int32),
        ("t_leak", ctypes.c_int32),
        ("gamma", ctypes.c_int32),
        ("psi2_over_gamma", ctypes.c_int32),
        ("b1", ctypes.c_int32),
        ("rho_hat_initial", ctypes.c_int32),
        ("rho_hat_max", ctypes.c_int32),
        ("s_max", ctypes.c_int32),
        ("force_limit", ctypes.c_int32),
        ("k0", I32x4),
        ("c0", I32x4),
        ("c0_hi", I32x4),
        ("m0", I32x4),
        ("reserved", ctypes.c_uint32),
        ("eps_p", ctypes.c_int64),
        ("fam_lambda", ctypes.POINTER(ctypes.c_int32)),
        ("fam_kd", ctypes.POINTER(ctypes.c_int32)),
    ]


class FracCornerInput(ctypes.Structure):
    """``frac_corner_input``."""

    _fields_ = [("delta", ctypes.c_int32), ("delta_dot", ctypes.c_int32), ("velocity", ctypes.c_int32)]


class FracCornerOutput(ctypes.Structure):
    """``frac_corner_output``."""

    _fields_ = [
        ("force", ctypes.c_int32),
        ("force_raw", ctypes.c_int16),
        ("saturated", ctypes.c_uint8),
        ("reserved", ctypes.c_uint8),
    ]


class FracCorner(ctypes.Structure):
    """``frac_corner``: states, sticky status, last-step diagnostics."""

    _fields_ = [
        ("q", ctypes.c_int32),
        ("r", ctypes.c_int32),
        ("rho_hat", ctypes.c_int32),
        ("s_int", ctypes.c_int32),
        ("b", ctypes.c_int32),
        ("status", ctypes.c_uint32),
        ("sigma", ctypes.c_int32),
        ("lambda", ctypes.c_int32),
        ("kd", ctypes.c_int32),
        ("rho_d", ctypes.c_int32),
        ("force_unsat", ctypes.c_int32),
        ("z", ctypes.c_int32),
        ("x_tilde", ctypes.c_int32),
        ("x_tilde_dot", ctypes.c_int32),
        ("xr_ddot", ctypes.c_int32),
        ("force", ctypes.c_int32),
        ("saturated", ctypes.c_uint8),
        ("index", ctypes.c_uint8),
        ("reserved", ctypes.c_uint8 * 2),
    ]


class FracControllerStruct(ctypes.Structure):
    """``frac_controller``."""

    _fields_ = [
        ("params", ctypes.c_void_p),
        ("corner", FracCorner * N_CORNERS),
        ("status", ctypes.c_uint32),
        ("mode", ctypes.c_uint8),
        ("reserved", ctypes.c_uint8 * 3),
    ]


class FracOutputState(ctypes.Structure):
    """``frac_output_state``: one corner's output stage."""

    _fields_ = [("force", ctypes.c_int16), ("ramping", ctypes.c_uint8), ("limit", ctypes.c_uint8)]


STRUCTS: dict[str, type[ctypes.Structure]] = {
    "frac_params": FracParams,
    "frac_corner_input": FracCornerInput,
    "frac_corner_output": FracCornerOutput,
    "frac_corner": FracCorner,
    "frac_controller": FracControllerStruct,
    "frac_output_state": FracOutputState,
}
#: padding fields: not exported by the C table
SKIP_FIELDS = frozenset({"reserved"})


def expected_abi() -> dict[str, int]:
    """Everything the binding assumes about the C library: constants, sizeof and offsetof, by C name."""
    out: dict[str, int] = {
        "FRAC_LAW_ABI_VERSION": ABI_VERSION,
        "FRAC_PARAMS_VERSION": PARAMS_VERSION,
        "FRAC_N_CORNERS": N_CORNERS,
        "FRAC_FAM_INDEX_BITS": FAM_INDEX_BITS,
        "FRAC_FAM_POINTS": FAM_POINTS,
        **F,
        **raw_conversion(),
        "FRAC_FORCE_RAW_MAX": FORCE_RAW_MAX_N,
        "FRAC_MODE_PASSIVE": MODES["passive"],
        "FRAC_MODE_CONSTANT_GAINS": MODES["constant-gains"],
        "FRAC_MODE_FUZZY": MODES["fuzzy"],
        "FRAC_STATUS_SATURATED": STATUS_SATURATED,
        "FRAC_LAW_STATUS_FORCE_LIMITED": STATUS_FORCE_LIMITED,
        "FRAC_LAW_STATUS_RHO_LIMITED": STATUS_RHO_LIMITED,
        "FRAC_LAW_STATUS_S_LIMITED": STATUS_S_LIMITED,
        "FRAC_LAW_STATUS_BAD_PARAMS": STATUS_BAD_PARAMS,
        "FRAC_LAW_STATUS_BAD_MODE": STATUS_BAD_MODE,
        "FRAC_OUTPUT_SLEW_N": OUTPUT_SLEW_N,
        "FRAC_OUTPUT_RAMP_N": OUTPUT_RAMP_N,
    }
    for cname, struct in STRUCTS.items():
        out[f"sizeof({cname})"] = ctypes.sizeof(struct)
        for field_name, *_ in struct._fields_:
            if field_name not in SKIP_FIELDS:
                out[f"{cname}.{field_name}"] = getattr(struct, field_name).offset
    return out
