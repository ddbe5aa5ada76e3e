"""The XCP address map of the FRAC ECU: the one description of what a calibration tool can name.

Everything the A2L file (``firmware/generated/frac_ecu.a2l``) and the C address map
(``firmware/generated/frac_xcp_map.{c,h}``) say comes from here, so the two cannot disagree:

* **characteristics** (calibration page, segment 0): the integer fields of ``frac_params``
  (the law's parameters, :class:`frac.codegen.calibration_header.LawConstants`) at
  ``CAL_ADDRESS + offsetof(frac_params, field)``, and the two FAM curves λ(z), K_D(z) of
  257 points at ``FAM_LAMBDA_ADDRESS`` / ``FAM_KD_ADDRESS``. Each has its Q format (the
  COMPU_METHOD), its limits (checked by the ECU before a write takes effect) and whether a
  tool may write it. Derived and structural constants (β, τ₀ and 1/τ₀, T, ε_d and 1/ε_d, ...)
  are read-only: the ECU cannot recompute them without a float exp or division, and a
  tool that changed one alone would make the set inconsistent (docs/xcp.md §11).
* **measurements**: ``frac_xcp_meas``, a snapshot the ECU fills after every control step
  (corner inputs, σ, λ, K_D, ρ̂, ρ_d, forces, status), at ``MEAS_ADDRESS``. Its C struct is
  generated from :data:`MEASUREMENTS`, so the layout is defined once.

Offsets of ``frac_params`` come from its ctypes mirror (:class:`frac.sil.abi.FracParams`,
checked against the C library's own offsetof table at load); the generated C file repeats
them as static assertions, so every target that compiles the firmware proves the A2L's
addresses for its own ABI (host x86-64, Cortex-M4, Cortex-M0+).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

from frac.codegen.calibration_header import CONSTANT_BITS, DESCRIPTIONS
from frac.codegen.fam_tables import FAM_POINTS, KD_BITS, LAMBDA_BITS
from frac.corners import CORNERS
from frac.sil.abi import FracParams

#: XCP address of byte 0 of ``frac_params`` (address extension 0); the map starts at its first law constant
CAL_ADDRESS = 0x0001_0000
FAM_LAMBDA_ADDRESS = 0x0001_1000
FAM_KD_ADDRESS = 0x0001_2000
MEAS_ADDRESS = 0x0002_0000

REGION_CAL, REGION_FAM_LAMBDA, REGION_FAM_KD, REGION_MEAS = range(4)
REGION_NAMES = ("CAL", "FAM_LAMBDA", "FAM_KD", "MEAS")

#: a2l datatype, C type, bytes, signed
TYPES = {
    "SBYTE": ("int8_t", 1, True), "UBYTE": ("uint8_t", 1, False),
    "SWORD": ("int16_t", 2, True), "UWORD": ("uint16_t", 2, False),
    "SLONG": ("int32_t", 4, True), "ULONG": ("uint32_t", 4, False),
    "A_INT64": ("int64_t", 8, True),
}  # fmt: skip

INT32_MAX = 2**31 - 1


@dataclass(frozen=True)
class Characteristic:
    """One calibration parameter (or curve) in the map."""

    name: str
    region: int
    offset: int  # bytes from the region's start
    datatype: str  # key of TYPES
    count: int  # elements (1 scalar, 4 per corner, FAM_POINTS curve)
    frac_bits: int  # physical = raw / 2^frac_bits
    unit: str
    description: str
    writable: bool
    minimum: float  # physical limits (A2L LOWER/UPPER_LIMIT, checked by the ECU)
    maximum: float
    quantum: int = 1  # raw value must be a multiple (force_limit: whole newtons)
    at_least_rho_hat_initial: bool = False  # rho_hat_max >= rho_hat_initial (the law's own rule)

    @property
    def size(self) -> int:
        return TYPES[self.datatype][1]

    @property
    def address(self) -> int:
        return region_address(self.region) + self.offset

    @property
    def raw_min(self) -> int:
        return _raw_ceil(self.minimum, self.frac_bits, self.quantum)

    @property
    def raw_max(self) -> int:
        top = (1 << (8 * self.size - 1)) - 1
        return min(_raw_floor(self.maximum, self.frac_bits, self.quantum), top)

    @property
    def is_curve(self) -> bool:
        return self.count == FAM_POINTS


@dataclass(frozen=True)
class Measurement:
    """One field of ``frac_xcp_meas`` (per corner: ``count`` 4, one A2L MEASUREMENT per corner)."""

    field: str
    datatype: str
    count: int
    frac_bits: int  # or a scale: physical = raw * factor
    factor: float
    unit: str
    description: str


def _raw_ceil(value: float, frac_bits: int, quantum: int) -> int:
    from math import ceil

    raw = ceil(value * 2**frac_bits)
    return -((-raw) // quantum) * quantum


def _raw_floor(value: float, frac_bits: int, quantum: int) -> int:
    from math import floor

    raw = floor(value * 2**frac_bits)
    return (raw // quantum) * quantum


def region_address(region: int) -> int:
    """XCP address of a region's first byte (CAL: the first law constant, ``CAL_ADDRESS + CAL_FIRST``)."""
    return (CAL_ADDRESS + CAL_FIRST, FAM_LAMBDA_ADDRESS, FAM_KD_ADDRESS, MEAS_ADDRESS)[region]


#: writable parameters and the calibration key whose allowed range (frac.calibration.limits, the one table of
#: the calibration's ranges) is their A2L limit. Everything else in frac_params is read-only.
WRITABLE_KEYS: dict[str, str] = {
    "sf1": "frac.schedule.SF1_per_s",
    "constant_lambda": "frac.constant_lambda_per_s",
    "constant_kd": "frac.constant_kd_n_s_per_m",
    "b1": "frac.B1",
    "rho_hat_max": "frac.rho_hat_max",  # and >= rho_hat_initial (checked by the ECU)
    "force_limit": "actuator.force_limit_n",  # whole newtons up to the DBC's actuator range
    "k0": "frac.nominal_stiffness_n_per_m",
    "c0": "frac.nominal_damping_n_s_per_m",
    "c0_hi": "frac.nominal_damping_above_split_n_s_per_m",
    "m0": "frac.nominal_mass_kg",
}


def _writable_limits() -> dict[str, tuple[float, float]]:
    from frac.calibration.limits import LIMITS

    return {name: LIMITS[key].range() for name, key in WRITABLE_KEYS.items()}


WRITABLE_LIMITS = _writable_limits()
# the FAM curves are derived tables (no calibration key of their own): the output universes' ranges
FAM_LAMBDA_LIMITS = (0.0, 100.0)  # 1/s: as lambda of the constant-gains mode
FAM_KD_LIMITS = (0.0, 100_000.0)  # N s/m: as K_D of the constant-gains mode

#: frac_params fields that are in the map: the law constants (not the version, not the table pointers)
_MAPPED = [f[0] for f in FracParams._fields_ if f[0] not in ("version", "reserved", "fam_lambda", "fam_kd")]
CAL_FIRST = getattr(FracParams, _MAPPED[0]).offset
CAL_END = getattr(FracParams, _MAPPED[-1]).offset + getattr(FracParams, _MAPPED[-1]).size


def _params_characteristics() -> list[Characteristic]:
    out = []
    for entry in FracParams._fields_:
        name, ctype = entry[0], entry[1]
        if name not in _MAPPED:
            continue
        field = getattr(FracParams, name)
        count = 4 if issubclass(ctype, ctypes.Array) else 1
        datatype = "A_INT64" if ctype is ctypes.c_int64 else "SLONG"
        bits = CONSTANT_BITS[name]
        what, unit = DESCRIPTIONS[name]
        writable = name in WRITABLE_LIMITS
        if writable:
            lo, hi = WRITABLE_LIMITS[name]
        else:  # the law's accepted domain, for display (the ECU refuses every write)
            lo, hi = 0.0, (2**63 - 1 if datatype == "A_INT64" else INT32_MAX) / 2**bits
        out.append(Characteristic(
            name=name, region=REGION_CAL, offset=field.offset - CAL_FIRST, datatype=datatype, count=count,
            frac_bits=bits, unit=unit, description=what + ("" if writable else " (read-only: derived or structural)"),
            writable=writable, minimum=lo, maximum=hi,
            quantum=(1 << bits) if name == "force_limit" else 1,
            at_least_rho_hat_initial=(name == "rho_hat_max"),
        ))  # fmt: skip
    return out


CHARACTERISTICS: tuple[Characteristic, ...] = (
    *_params_characteristics(),
    Characteristic("fam_lambda", REGION_FAM_LAMBDA, 0, "SLONG", FAM_POINTS, LAMBDA_BITS, "1/s",
                   "lambda(z) of the fuzzy schedule at z_k = -1 + k/128 (Table 1, Q8.24)", True, *FAM_LAMBDA_LIMITS),
    Characteristic("fam_kd", REGION_FAM_KD, 0, "SLONG", FAM_POINTS, KD_BITS, "N s/m",
                   "K_D(z) of the fuzzy schedule at z_k = -1 + k/128 (Table 1 FAM, Q18.14)", True, *FAM_KD_LIMITS),
)  # fmt: skip

#: the fields of frac_xcp_meas, largest type first (no padding); per-corner fields have count 4
MEASUREMENTS: tuple[Measurement, ...] = (
    Measurement("sigma", "SLONG", 4, 26, 1.0, "m/s", "sliding variable sigma (eq. 9)"),
    Measurement("lambda", "SLONG", 4, 24, 1.0, "1/s", "lambda used this step"),
    Measurement("kd", "SLONG", 4, 14, 1.0, "N s/m", "K_D used this step"),
    Measurement("rho_hat", "SLONG", 4, 26, 1.0, "", "adaptive estimate rho_hat (eq. 14)"),
    Measurement("rho_d", "SLONG", 4, 16, 1.0, "N", "disturbance bound rho_d1 + rho_d2 (eq. 13)"),
    Measurement("s_int", "SLONG", 4, 26, 1.0, "m", "S = integral of |sigma| dt"),
    Measurement("x_tilde", "SLONG", 4, 28, 1.0, "m", "tracking error x_tilde"),
    Measurement("force", "SLONG", 4, 16, 1.0, "N", "law output u_out after the clamp"),
    Measurement("law_status", "ULONG", 4, 0, 1.0, "", "sticky FRAC_STATUS_* flags of the corner"),
    Measurement("cycle_counter", "ULONG", 1, 0, 1.0, "", "control steps since power-on"),
    Measurement("deflection", "SWORD", 4, 0, 5e-6, "m", "received suspension deflection (sensor frame)"),
    Measurement("deflection_rate", "SWORD", 4, 0, 1e-4, "m/s", "received deflection rate"),
    Measurement("velocity", "SWORD", 4, 0, 1e-4, "m/s", "received upper-end velocity"),
    Measurement("force_cmd", "SWORD", 4, 0, 1.0, "N", "force commanded in ActuatorCmd (0 N when faulted)"),
    Measurement("corner_state", "UBYTE", 4, 0, 1.0, "", "corner input health: 0 INIT, 1 OK, 2 FAULT"),
    Measurement("mode", "UBYTE", 1, 0, 1.0, "", "control mode: 0 PASSIVE, 1 CONSTANT_GAINS, 2 FUZZY"),
    Measurement("ecu_page", "UBYTE", 1, 0, 1.0, "", "calibration page the law runs on: 0 working (RAM), 1 reference"),
    Measurement("reserved", "UBYTE", 2, 0, 1.0, "", "padding, 0"),
)


def measurement_offsets() -> dict[str, int]:
    """Byte offset of each ``frac_xcp_meas`` field (natural alignment; the order above leaves no padding)."""
    out, pos = {}, 0
    for m in MEASUREMENTS:
        size = TYPES[m.datatype][1]
        if pos % size:
            raise ValueError(f"frac_xcp_meas.{m.field} would need padding; reorder MEASUREMENTS")
        out[m.field] = pos
        pos += size * m.count
    out["__size__"] = pos
    return out


MEAS_SIZE = measurement_offsets()["__size__"]


@dataclass(frozen=True)
class Signal:
    """One scalar measurement as the A2L and ``frac xcp`` name it (``sigma_FL``, ``cycle_counter``)."""

    name: str
    address: int
    datatype: str
    factor: float  # physical = raw * factor
    unit: str
    description: str


def signals() -> tuple[Signal, ...]:
    """Every scalar measurement (per-corner fields split into ``<field>_FL`` .. ``_RR``)."""
    offsets = measurement_offsets()
    out = []
    for m in MEASUREMENTS:
        if m.field == "reserved":
            continue
        size = TYPES[m.datatype][1]
        factor = m.factor / 2**m.frac_bits
        for i in range(m.count):
            name = f"{m.field}_{CORNERS[i]}" if m.count == 4 else m.field
            desc = f"{m.description}, {CORNERS[i]}" if m.count == 4 else m.description
            out.append(Signal(name, MEAS_ADDRESS + offsets[m.field] + i * size, m.datatype, factor, m.unit, desc))
    return tuple(out)


def characteristic(name: str) -> Characteristic:
    for c in CHARACTERISTICS:
        if c.name == name:
            return c
    raise KeyError(name)


def region_length(region: int) -> int:
    if region == REGION_CAL:
        return CAL_END - CAL_FIRST
    if region == REGION_MEAS:
        return MEAS_SIZE
    return FAM_POINTS * 4
