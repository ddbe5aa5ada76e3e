"""Software-in-the-loop binding of the fixed-point C law (libfrac_sil.so) through ctypes.

:class:`FixedFracController` runs the C library behind the :class:`~frac.controllers.base.Controller`
interface: each period it quantises the float measurements to the DBC's raw integers exactly as
the CAN harness does (``raw = round_half_even(x / LSB)`` in double arithmetic, like cantools,
then saturated to int16), makes ONE C call for every car (``frac_sil_step_batch``), and returns
the actuator frame's integer newtons as floats. The same raw frames through the ECU give the
same integers (SIL = HIL bit for bit): the ECU calls the same ``frac_controller_step``.

Parameters: built at run time from the given calibration by the code that writes
firmware/generated/frac_calibration.c (:func:`frac.codegen.calibration_header.law_constants`,
:func:`frac.codegen.fam_tables.fam_tables`), so a user's TOML runs in SIL without regenerating.

The library is found in this order:

1. the environment variable ``FRAC_SIL_LIBRARY`` (path of a built ``libfrac_sil.so``);
2. ``build/sil/libfrac_sil.so`` in the repository, (re)built on demand with CMake
   (``cmake -S . -B build/sil -DFRAC_BUILD_TESTS=OFF``, target ``frac_sil``) when it is missing
   or older than a firmware source.

At load the binding compares the structure layouts, format constants and version it assumes
with the ones the C library exports (``frac_abi_*``); any difference raises
:class:`FirmwareLayoutError`.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frac.calibration import Calibration
from frac.codegen import REPO_ROOT
from frac.codegen.calibration_header import (
    ABI_VERSION,
    FORCE_RAW_MAX_N,
    N_CORNERS,
    PARAMS_VERSION,
    F,
    LawConstants,
    law_constants,
)
from frac.codegen.fam_tables import FAM_INDEX_BITS, FAM_POINTS, fam_tables
from frac.controllers.base import Controller, ControllerError

LIBRARY_ENV_VAR = "FRAC_SIL_LIBRARY"
DEFAULT_BUILD_DIR = REPO_ROOT / "build" / "sil"
LIBRARY_NAME = "libfrac_sil.so"

#: DBC scaling of the corner sensor signals (dbc/frac.dbc; checked by tests/python/test_firmware_binding.py)
DEFLECTION_LSB_M = 5e-6
RATE_LSB_M_S = 1e-4
VELOCITY_LSB_M_S = 1e-4
#: raw -> internal conversion of frac_input_from_raw: round(LSB * 2^(F + shift)), shift
RAW_DEFLECTION_MUL, RAW_DEFLECTION_SHIFT = 703687442, 16
RAW_RATE_MUL, RAW_RATE_SHIFT = 439804651, 15

MODES = {"passive": 0, "fixed": 1, "fuzzy": 2}

STATUS_SATURATED = 1 << 0
STATUS_DIV_BY_ZERO = 1 << 1
STATUS_DOMAIN = 1 << 2
STATUS_FORCE_LIMITED = 1 << 8
STATUS_RHO_LIMITED = 1 << 9
STATUS_S_LIMITED = 1 << 10
STATUS_BAD_PARAMS = 1 << 11
STATUS_BAD_MODE = 1 << 12

_SOURCE_DIRS = ("firmware/src", "firmware/include", "firmware/generated", "firmware/cmake")


class FirmwareError(ValueError):
    """The C library cannot be found, built or used; the message is one line."""


class FirmwareLayoutError(FirmwareError):
    """The loaded library's structure layout or constants differ from what this binding assumes."""


# --------------------------------------------------------------------------- C structures (frac_law.h)

_I32x4 = ctypes.c_int32 * N_CORNERS


class FracParams(ctypes.Structure):
    """``frac_params``."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("beta", ctypes.c_int32),
        ("tau", ctypes.c_int32),
        ("inv_tau", ctypes.c_int32),
        ("sf1", ctypes.c_int32),
        ("fixed_lambda", ctypes.c_int32),
        ("fixed_kd", ctypes.c_int32),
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
        ("k0", _I32x4),
        ("c0", _I32x4),
        ("m0", _I32x4),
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


_STRUCTS: dict[str, type[ctypes.Structure]] = {
    "frac_params": FracParams,
    "frac_corner_input": FracCornerInput,
    "frac_corner_output": FracCornerOutput,
    "frac_corner": FracCorner,
    "frac_controller": FracControllerStruct,
}
_SKIP_FIELDS = {"reserved"}


def expected_abi() -> dict[str, int]:
    """Everything the binding assumes about the C library: constants, sizeof and offsetof, by C name."""
    out: dict[str, int] = {
        "FRAC_LAW_ABI_VERSION": ABI_VERSION,
        "FRAC_PARAMS_VERSION": PARAMS_VERSION,
        "FRAC_N_CORNERS": N_CORNERS,
        "FRAC_FAM_INDEX_BITS": FAM_INDEX_BITS,
        "FRAC_FAM_POINTS": FAM_POINTS,
        **F,
        "FRAC_RAW_DEFLECTION_MUL": RAW_DEFLECTION_MUL,
        "FRAC_RAW_DEFLECTION_SHIFT": RAW_DEFLECTION_SHIFT,
        "FRAC_RAW_RATE_MUL": RAW_RATE_MUL,
        "FRAC_RAW_RATE_SHIFT": RAW_RATE_SHIFT,
        "FRAC_FORCE_RAW_MAX": FORCE_RAW_MAX_N,
        "FRAC_MODE_PASSIVE": MODES["passive"],
        "FRAC_MODE_FIXED": MODES["fixed"],
        "FRAC_MODE_FUZZY": MODES["fuzzy"],
        "FRAC_STATUS_SATURATED": STATUS_SATURATED,
        "FRAC_LAW_STATUS_FORCE_LIMITED": STATUS_FORCE_LIMITED,
        "FRAC_LAW_STATUS_RHO_LIMITED": STATUS_RHO_LIMITED,
        "FRAC_LAW_STATUS_S_LIMITED": STATUS_S_LIMITED,
        "FRAC_LAW_STATUS_BAD_PARAMS": STATUS_BAD_PARAMS,
        "FRAC_LAW_STATUS_BAD_MODE": STATUS_BAD_MODE,
    }
    for cname, struct in _STRUCTS.items():
        out[f"sizeof({cname})"] = ctypes.sizeof(struct)
        for field_name, *_ in struct._fields_:
            if field_name not in _SKIP_FIELDS:
                out[f"{cname}.{field_name}"] = getattr(struct, field_name).offset
    return out


# --------------------------------------------------------------------------- library


def _newest_source_mtime() -> float:
    newest = (REPO_ROOT / "CMakeLists.txt").stat().st_mtime
    for d in _SOURCE_DIRS:
        for p in (REPO_ROOT / d).rglob("*"):
            if p.is_file() and p.suffix in {".c", ".h", ".cmake"}:
                newest = max(newest, p.stat().st_mtime)
    return newest


def cmake_build_target(
    build_dir: Path, target: str, configure_args: list[str], error: type[Exception], hint: str
) -> None:
    """Configure the repository with CMake into ``build_dir`` and build ``target``.

    Failures raise ``error`` with one line: the first compiler/CMake line mentioning an error.
    ``hint`` tells the user what to do instead when cmake itself is missing.
    """
    cmake = shutil.which("cmake")
    if cmake is None:
        raise error(f"cmake not found: install it, or {hint}")
    steps = [
        [cmake, "-S", str(REPO_ROOT), "-B", str(build_dir), *configure_args],
        [cmake, "--build", str(build_dir), "--target", target, "-j2"],
    ]
    for cmd in steps:
        result = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if result.returncode != 0:
            lines = [ln.strip() for ln in (result.stderr + result.stdout).splitlines() if ln.strip()]
            errors = [ln for ln in lines if "error" in ln.lower()] or lines or ["no output"]
            raise error(f"building {target} failed ({' '.join(cmd[1:3])}): {errors[0]}")


def build_library(build_dir: Path = DEFAULT_BUILD_DIR) -> Path:
    """Configure and build the ``frac_sil`` target with CMake into ``build_dir``; return the library path."""
    cmake_build_target(
        build_dir, "frac_sil", ["-DFRAC_BUILD_TESTS=OFF", "-DCMAKE_BUILD_TYPE=Release"], FirmwareError,
        f"set {LIBRARY_ENV_VAR} to a built {LIBRARY_NAME}",
    )  # fmt: skip
    path = build_dir / LIBRARY_NAME
    if not path.is_file():
        raise FirmwareError(f"cmake built target frac_sil but {path} does not exist")
    return path


def find_library(build: bool = True) -> Path:
    """Path of libfrac_sil.so: ``$FRAC_SIL_LIBRARY``, else build/sil (built or rebuilt if stale and ``build``)."""
    env = os.environ.get(LIBRARY_ENV_VAR)
    if env:
        path = Path(env)
        if not path.is_file():
            raise FirmwareError(f"{LIBRARY_ENV_VAR}={env} is not a file")
        return path
    path = DEFAULT_BUILD_DIR / LIBRARY_NAME
    if build and (not path.is_file() or path.stat().st_mtime < _newest_source_mtime()):
        return build_library(DEFAULT_BUILD_DIR)
    if not path.is_file():
        raise FirmwareError(
            f"{path} not found; build it (cmake --build build/sil --target frac_sil) or set {LIBRARY_ENV_VAR}"
        )
    return path


_P = ctypes.c_void_p
_SZ = ctypes.c_size_t


@dataclass
class SilLibrary:
    """The loaded library with typed entry points."""

    path: Path
    cdll: ctypes.CDLL

    def abi(self) -> dict[str, int]:
        """The layout table the library exports (``frac_abi_*``)."""
        n = self.cdll.frac_abi_count()
        out = {}
        for i in range(n):
            name = self.cdll.frac_abi_name(i)
            out[name.decode("ascii")] = int(self.cdll.frac_abi_value(i))
        return out


def declare_functions(
    cdll: ctypes.CDLL, signatures: Mapping[str, tuple[object, list[object]]], missing: Callable[[str], Exception]
) -> None:
    """Set restype/argtypes of every function in ``signatures``; a missing export raises ``missing(name)``."""
    for name, (restype, argtypes) in signatures.items():
        try:
            fn = getattr(cdll, name)
        except AttributeError:
            raise missing(name) from None
        fn.restype = restype
        fn.argtypes = argtypes


def _declare(cdll: ctypes.CDLL) -> None:
    sig: dict[str, tuple[object, list[object]]] = {
        "frac_abi_version": (ctypes.c_uint32, []),
        "frac_abi_count": (ctypes.c_uint32, []),
        "frac_abi_name": (ctypes.c_char_p, [ctypes.c_uint32]),
        "frac_abi_value": (ctypes.c_int64, [ctypes.c_uint32]),
        "frac_sil_init_batch": (ctypes.c_uint32, [_P, _SZ, _P]),
        "frac_sil_set_mode_batch": (ctypes.c_uint32, [_P, _SZ, ctypes.c_uint8]),
        "frac_sil_reset_batch": (None, [_P, _SZ]),
        "frac_sil_reset_adaptation_batch": (None, [_P, _SZ]),
        "frac_sil_step_batch": (ctypes.c_uint32, [_P, _SZ, _P, _P]),
        "frac_sil_inputs_from_raw": (None, [_P, _SZ, _P]),
        "frac_sil_fam_batch": (None, [_P, _P, _SZ, _P, _P]),
        "frac_sil_schedule_batch": (None, [_P, _P, _SZ, ctypes.c_int32, _P]),
        "frac_sil_params_check": (ctypes.c_uint32, [_P]),
    }
    declare_functions(
        cdll, sig, lambda name: FirmwareLayoutError(f"the C library does not export {name}(); rebuild it")
    )


def check_layout(lib: SilLibrary, expected: Mapping[str, int] | None = None) -> None:
    """Raise :class:`FirmwareLayoutError` unless the library's ABI table equals ``expected``."""
    want = dict(expected_abi() if expected is None else expected)
    have = lib.abi()
    version = int(lib.cdll.frac_abi_version())
    if version != want.get("FRAC_LAW_ABI_VERSION", ABI_VERSION):
        wanted = want.get("FRAC_LAW_ABI_VERSION")
        raise FirmwareLayoutError(f"{lib.path}: ABI version {version}, binding expects {wanted}")
    diffs = [f"{k}: C {have.get(k, 'missing')} != Python {v}" for k, v in want.items() if have.get(k) != v]
    extra = sorted(set(have) - set(want))
    if extra:
        diffs.append(f"{extra[0]} exported by C but unknown to the binding")
    if diffs:
        more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
        raise FirmwareLayoutError(f"{lib.path.name} layout differs from host/frac/firmware.py: {diffs[0]}{more}")


_CACHE: dict[Path, SilLibrary] = {}


def load_library(path: Path | None = None) -> SilLibrary:
    """Load (once per path) and layout-check the SIL library."""
    p = (path if path is not None else find_library()).resolve()
    if p in _CACHE:
        return _CACHE[p]
    try:
        cdll = ctypes.CDLL(str(p))
    except OSError as exc:
        raise FirmwareError(f"cannot load {p}: {exc}") from None
    _declare(cdll)
    lib = SilLibrary(p, cdll)
    check_layout(lib)
    _CACHE[p] = lib
    return lib


# --------------------------------------------------------------------------- parameters


@dataclass
class ParamsBlock:
    """A ``frac_params`` in memory with the FAM tables it points to (kept alive together)."""

    struct: FracParams
    fam_lambda: np.ndarray  # (FAM_POINTS,) int32, Q8.24 1/s
    fam_kd: np.ndarray  # (FAM_POINTS,) int32, Q18.14 N s/m
    constants: LawConstants

    @property
    def address(self) -> int:
        return ctypes.addressof(self.struct)


def make_params(cal: Calibration) -> ParamsBlock:
    """``frac_params`` for ``cal``, built by the generator's own conversion code."""
    c = law_constants(cal)
    tables = fam_tables(cal)
    lam = np.ascontiguousarray(tables.lambda_q24, dtype=np.int32)
    kd = np.ascontiguousarray(tables.kd_q14, dtype=np.int32)
    s = FracParams()
    s.version = PARAMS_VERSION
    for name, value in c.as_dict().items():
        if isinstance(value, tuple):
            setattr(s, name, _I32x4(*value))
        else:
            setattr(s, name, value)
    s.fam_lambda = lam.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))
    s.fam_kd = kd.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))
    return ParamsBlock(s, lam, kd, c)


# --------------------------------------------------------------------------- quantisation


def quantise_sensors(deflection_m: np.ndarray, rate_m_s: np.ndarray, velocity_m_s: np.ndarray) -> np.ndarray:
    """DBC raw integers of the corner sensors, shape ``(*shape, 3)`` int16 (deflection, rate, velocity).

    cantools' rule: ``round_half_even(value / factor)`` in double arithmetic, saturated to the
    signal's 16 bits. Non-finite values raise :class:`ControllerError`.
    """
    out = np.empty((*np.shape(deflection_m), 3), dtype=np.int16)
    for j, (x, lsb) in enumerate(
        ((deflection_m, DEFLECTION_LSB_M), (rate_m_s, RATE_LSB_M_S), (velocity_m_s, VELOCITY_LSB_M_S))
    ):
        scaled = np.rint(np.asarray(x, dtype=np.float64) / lsb)
        if not np.all(np.isfinite(scaled)):
            raise ControllerError("non-finite sensor value given to the fixed-point controller")
        out[..., j] = np.clip(scaled, -32768, 32767)
    return out


def raw_to_physical(raw: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The physical values the raw integers stand for (what the float reference is fed in the open-loop test)."""
    r = np.asarray(raw, dtype=np.float64)
    return r[..., 0] * DEFLECTION_LSB_M, r[..., 1] * RATE_LSB_M_S, r[..., 2] * VELOCITY_LSB_M_S


# --------------------------------------------------------------------------- the controller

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
    "rho_hat": ("rho_hat", F["FRAC_F_SIGMA"]),
    "s_int": ("sigma_integral_m", F["FRAC_F_SIGMA"]),
}


class FixedFracController(Controller):
    """The fixed-point C law (SIL) behind the Controller interface; ``mode`` as :class:`FracController`."""

    name = "frac-fixed"

    def __init__(self, cal: Calibration, n_cars: int = 1, mode: str = "fuzzy", library: Path | None = None) -> None:
        super().__init__(n_cars)
        self.lib = load_library(library)
        self.params = make_params(cal)
        status = self.lib.cdll.frac_sil_params_check(self.params.address)
        if status != 0:
            raise FirmwareError(f"the C law refused the parameters of {cal.source or 'the calibration'} (0x{status:x})")
        self._ctrls = (FracControllerStruct * self.n_cars)()
        self._ctrl_ptr = ctypes.addressof(self._ctrls)
        self._view = np.frombuffer(memoryview(self._ctrls), dtype=np.dtype(FracControllerStruct))
        self._corners = self._view["corner"]  # structured (n_cars, 4)
        self._raw = np.zeros((self.n_cars, N_CORNERS, 3), dtype=np.int16)
        self._force_raw = np.zeros((self.n_cars, N_CORNERS), dtype=np.int16)
        self._raw_ptr = self._raw.ctypes.data
        self._force_ptr = self._force_raw.ctypes.data
        self.lib.cdll.frac_sil_init_batch(self._ctrl_ptr, self.n_cars, self.params.address)
        self.mode = ""
        self.set_mode(mode)

    @property
    def address(self) -> int:
        """Address of the ``frac_controller[n_cars]`` array (for direct calls of the ``frac_sil_*`` functions)."""
        return self._ctrl_ptr

    def set_mode(self, mode: str) -> None:
        """``"passive"``, ``"fixed"`` or ``"fuzzy"``; states are kept (bumpless)."""
        if mode not in MODES:
            raise ControllerError(f"unknown FRAC mode {mode!r}; choose one of {', '.join(MODES)}")
        self.lib.cdll.frac_sil_set_mode_batch(self._ctrl_ptr, self.n_cars, MODES[mode])
        self.mode = mode

    def reset_adaptation(self) -> None:
        """Tester command "reset adaptation": ρ̂ back to ρ̂(0), ∫|σ|dt to 0; filters kept."""
        self.lib.cdll.frac_sil_reset_adaptation_batch(self._ctrl_ptr, self.n_cars)

    def reset(self) -> None:
        self.lib.cdll.frac_sil_reset_batch(self._ctrl_ptr, self.n_cars)

    def step_raw(self, raw: np.ndarray) -> np.ndarray:
        """One period from DBC raw integers ``(n_cars, 4, 3)``; returns the frames' newtons, int16 ``(n_cars, 4)``."""
        self._raw[...] = raw
        self.lib.cdll.frac_sil_step_batch(self._ctrl_ptr, self.n_cars, self._raw_ptr, self._force_ptr)
        return self._force_raw.copy()

    def step(
        self, deflection_m: np.ndarray, deflection_rate_m_s: np.ndarray, upper_velocity_m_s: np.ndarray
    ) -> np.ndarray:
        self._check_shape(deflection_m, deflection_rate_m_s, upper_velocity_m_s)
        self._raw[...] = quantise_sensors(deflection_m, deflection_rate_m_s, upper_velocity_m_s)
        self.lib.cdll.frac_sil_step_batch(self._ctrl_ptr, self.n_cars, self._raw_ptr, self._force_ptr)
        return self._force_raw.astype(np.float64)

    def diagnostics(self) -> dict[str, np.ndarray]:
        """σ, λ, K_D, ρ̂_d, unsaturated force, z, x̃, x̃̇, ẍ_r (last step) and ρ̂, each ``(n_cars, 4)``, physical units."""
        c = self._corners
        return {name: c[field] * 2.0**-bits for field, (name, bits) in _DIAG_FIELDS.items()}

    def states(self) -> dict[str, np.ndarray]:
        """Filter states q (m/s), r (m), ρ̂ and S = ∫|σ|dt (m), each ``(n_cars, 4)``."""
        c = self._corners
        return {name: c[field] * 2.0**-bits for field, (name, bits) in _STATE_FIELDS.items()}

    def raw_states(self) -> dict[str, np.ndarray]:
        """The integer corner fields (copies), keyed by C field name, each ``(n_cars, 4)``."""
        c = self._corners
        return {name: np.array(c[name]) for name, *_ in FracCorner._fields_ if name not in _SKIP_FIELDS}

    def status(self) -> np.ndarray:
        """Sticky status word per corner, OR-ed with the controller's, uint32 ``(n_cars, 4)``."""
        return self._corners["status"] | self._view["status"][:, None]

    def clear_status(self) -> None:
        self._corners["status"] = 0
        self._view["status"] = 0
