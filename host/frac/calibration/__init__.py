"""The calibration file: vehicle, actuator, timing, sensor and controller parameters.

One TOML file (``default.toml`` beside this module, or a user's copy) is the single
source of these facts. Python reads it here; ``python -m frac.codegen`` turns the
same file into ``firmware/generated/frac_calibration.h``.

Every error in the file is reported as one :class:`CalibrationError` whose message
names the key, its value and the allowed range. The checks are made once, here, at load:
each value against its row of the plausibility table (:mod:`frac.calibration.limits`), then
the checks of every consumer (plant, metrics, float law, fixed-point parameters and tables:
:mod:`frac.calibration.consumers`). A file that loads runs in every command (docs/calibration.md).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from frac.calibration.limits import limit

DEFAULT_CALIBRATION_PATH = Path(__file__).with_name("default.toml")
SCHEMA_VERSION = 1


class CalibrationError(ValueError):
    """A calibration file that cannot be used; the message is one line naming the key."""


Triangle = tuple[float, float, float]


@dataclass(frozen=True)
class Vehicle:
    """Appendix C full-car parameters (SI units, corners FL, FR, RL, RR)."""

    sprung_mass_kg: float
    pitch_inertia_kg_m2: float
    roll_inertia_kg_m2: float
    unsprung_mass_kg: tuple[float, float, float, float]
    damping_n_s_per_m: tuple[float, float, float, float]
    stiffness_n_per_m: tuple[float, float, float, float]
    tyre_stiffness_n_per_m: tuple[float, float, float, float]
    cg_to_front_axle_m: float
    cg_to_rear_axle_m: float
    cg_to_left_side_m: float
    cg_to_right_side_m: float
    speed_m_per_s: float
    gravity_m_per_s2: float

    @property
    def wheelbase_m(self) -> float:
        return self.cg_to_front_axle_m + self.cg_to_rear_axle_m

    @property
    def corner_longitudinal_m(self) -> tuple[float, float, float, float]:
        """Signed longitudinal arm of each corner (+a front, -b rear)."""
        a, b = self.cg_to_front_axle_m, self.cg_to_rear_axle_m
        return (a, a, -b, -b)

    @property
    def corner_lateral_m(self) -> tuple[float, float, float, float]:
        """Signed lateral arm of each corner (-c left, +d right), Appendix A."""
        c, d = self.cg_to_left_side_m, self.cg_to_right_side_m
        return (-c, d, -c, d)

    def static_sprung_share_kg(self) -> tuple[float, float, float, float]:
        """Each corner's static share of the sprung mass (lever rule on a and b, c and d)."""
        a, b = self.cg_to_front_axle_m, self.cg_to_rear_axle_m
        c, d = self.cg_to_left_side_m, self.cg_to_right_side_m
        front, rear = b / (a + b), a / (a + b)
        left, right = d / (c + d), c / (c + d)
        m = self.sprung_mass_kg
        return (m * front * left, m * front * right, m * rear * left, m * rear * right)

    def static_tyre_load_n(self) -> tuple[float, float, float, float]:
        """Static vertical tyre load per corner: sprung share plus unsprung mass, times g."""
        share = self.static_sprung_share_kg()
        g = self.gravity_m_per_s2
        return tuple((s + mu) * g for s, mu in zip(share, self.unsprung_mass_kg, strict=True))  # type: ignore[return-value]


@dataclass(frozen=True)
class Actuator:
    force_limit_n: float


@dataclass(frozen=True)
class Timing:
    control_rate_hz: float
    plant_substeps: int

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.control_rate_hz


@dataclass(frozen=True)
class SensorRanges:
    deflection_range_m: float
    deflection_rate_range_m_per_s: float
    velocity_range_m_per_s: float


@dataclass(frozen=True)
class FuzzySchedule:
    """Table 1: single-input Mamdani scheduling of lambda and K_D from -de/dt / e."""

    SF1_per_s: float
    SF2_KD: float
    SF2_lambda: float
    input_sets: dict[str, Triangle]
    lambda_sets: dict[str, Triangle]
    kd_sets: dict[str, Triangle]
    rules: dict[str, tuple[str, str]]  # input set -> (lambda set, K_D set)


@dataclass(frozen=True)
class FracGains:
    """Appendix B gains and the bounds this project adds (docs/control-law.md)."""

    reference_time_constant_s: float
    eps_d: float
    eps_p: float
    alpha1: float
    gamma: float
    psi: float
    B1: float
    rho_hat_initial: float
    rho_hat_max: float
    rho_hat_leakage_per_s: float
    sigma_integral_max_m: float
    nominal_stiffness_n_per_m: tuple[float, float, float, float]
    nominal_damping_n_s_per_m: tuple[float, float, float, float]
    nominal_mass_kg: tuple[float, float, float, float]
    constant_kd_n_s_per_m: float
    constant_lambda_per_s: float
    schedule: FuzzySchedule


@dataclass(frozen=True)
class FlcParams:
    """Appendix D classical two-input Mamdani FLC."""

    error_range_m: float
    error_rate_range_m_per_s: float
    force_range_n: float
    rules: tuple[tuple[str, ...], ...]
    input_sets: dict[str, Triangle]
    output_sets: dict[str, Triangle]


@dataclass(frozen=True)
class PidParams:
    kp_n_per_m: float
    ki_n_per_m_s: float
    kd_n_s_per_m: float
    integral_limit_m_s: float


@dataclass(frozen=True)
class Calibration:
    vehicle: Vehicle
    actuator: Actuator
    timing: Timing
    sensors: SensorRanges
    frac: FracGains
    flc: FlcParams
    pid: PidParams
    source: str = field(default="", compare=False)


# ---------------------------------------------------------------------------
# Parsing with one-line errors


#: keys renamed since FRAC 0.1: new dotted key -> old dotted key
RENAMED_KEYS = {
    "frac.constant_kd_n_s_per_m": "frac.fixed_kd_n_s_per_m",
    "frac.constant_lambda_per_s": "frac.fixed_lambda_per_s",
}


class _Table:
    """A TOML table with its dotted path, so every error names the full key."""

    def __init__(self, data: dict[str, Any], path: str) -> None:
        self.data = data
        self.path = path
        self.used: set[str] = set()

    def _key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def raw(self, name: str) -> Any:
        if name not in self.data:
            old = RENAMED_KEYS.get(self._key(name))
            if old is not None and old.rsplit(".", 1)[-1] in self.data:
                raise CalibrationError(f"key '{old}' is now called '{self._key(name)}': rename it in the calibration")
            raise CalibrationError(f"missing key '{self._key(name)}'")
        self.used.add(name)
        return self.data[name]

    def table(self, name: str) -> _Table:
        value = self.raw(name)
        if not isinstance(value, dict):
            raise CalibrationError(f"'{self._key(name)}' must be a table")
        return _Table(value, self._key(name))

    def _checked(self, key: str, value: object, row_key: str | None = None) -> float:
        """``value`` as a float after the type check and the plausibility row of ``row_key`` (default ``key``)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise CalibrationError(f"'{key}' must be a number, got {_show(value)}")
        try:
            number = float(value)
        except OverflowError:  # a TOML integer beyond any double
            raise CalibrationError(
                f"'{key}' = {_show(value)} is outside the allowed range {_range_text(row_key or key)}"
            ) from None
        problem = limit(row_key or key).violation(key, number)
        if problem is not None:
            raise CalibrationError(problem)
        return number

    def number(self, name: str, *, positive: bool = False, non_negative: bool = False) -> float:
        """A number within its row of :data:`frac.calibration.limits.LIMITS` (``positive`` / ``non_negative``:
        the sign rules of FRAC 0.1, kept for callers that still pass them; the row is the range)."""
        key = self._key(name)
        value = self._checked(key, self.raw(name))
        if (positive and value <= 0.0) or (non_negative and value < 0.0):
            raise CalibrationError(f"'{key}' must be {'> 0' if positive else '>= 0'}, got {value!r}")
        return value

    def integer(self, name: str) -> int:
        """A TOML integer within its row of the table."""
        key = self._key(name)
        value = self.raw(name)
        if isinstance(value, bool) or not isinstance(value, int):
            raise CalibrationError(f"'{key}' must be an integer, got {_show(value)}")
        if not -(2**53) <= value <= 2**53:
            raise CalibrationError(f"'{key}' = {_show(value)} is outside the allowed range {_range_text(key)}")
        self._checked(key, value)
        return value

    def corners(self, name: str, *, positive: bool = True) -> tuple[float, float, float, float]:
        """Four numbers (FL, FR, RL, RR), each within the key's row (``positive``: ignored, the row decides)."""
        key = self._key(name)
        value = self.raw(name)
        if not isinstance(value, list) or len(value) != 4:
            raise CalibrationError(f"'{key}' must be a list of 4 numbers (FL, FR, RL, RR), got {_show(value)}")
        out = [self._checked(f"{key}[{i}]", item, key) for i, item in enumerate(value)]
        return (out[0], out[1], out[2], out[3])

    def corners_or(
        self, name: str, keyword: str, default: tuple[float, float, float, float]
    ) -> tuple[float, float, float, float]:
        """``keyword`` (the values ``default``, derived from other keys) or four numbers; both within the row."""
        key = self._key(name)
        value = self.raw(name)
        if value == keyword:
            for i, item in enumerate(default):
                problem = limit(key).violation(f"{key}[{i}]", item)
                if problem is not None:
                    raise CalibrationError(f"{problem}; \"{keyword}\" gives these values: set them explicitly")
            return default
        if isinstance(value, str):
            raise CalibrationError(f"'{key}' must be \"{keyword}\" or a list of 4 numbers, got {value!r}")
        return self.corners(name)

    def triangles(self, name: str) -> dict[str, Triangle]:
        sets = self.table(name)
        if not sets.data:
            raise CalibrationError(f"'{sets.path}' must define at least one fuzzy set")
        out: dict[str, Triangle] = {}
        for set_name, value in sets.data.items():
            key = f"{sets.path}.{set_name}"
            if not isinstance(value, list) or len(value) != 3:
                raise CalibrationError(f"'{key}' must be a triangle [left, peak, right], got {_show(value)}")
            left, peak, right = (self._checked(f"{key}[{i}]", v, f"{sets.path}.*") for i, v in enumerate(value))
            if not left <= peak <= right or left == right:
                raise CalibrationError(f"'{key}' must satisfy left <= peak <= right and left < right, got {value}")
            out[set_name] = (left, peak, right)
            sets.used.add(set_name)
        return out

    def check_unknown(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise CalibrationError(f"unknown key '{self._key(unknown[0])}'")


def _show(value: object) -> str:
    """A value for an error message: repr, cut to one short line."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _range_text(key: str) -> str:
    lo, hi = limit(key).range()
    return f"{lo:g} .. {hi:g} {limit(key).unit}".rstrip()


def _parse_vehicle(t: _Table) -> Vehicle:
    v = Vehicle(
        sprung_mass_kg=t.number("sprung_mass_kg"),
        pitch_inertia_kg_m2=t.number("pitch_inertia_kg_m2"),
        roll_inertia_kg_m2=t.number("roll_inertia_kg_m2"),
        unsprung_mass_kg=t.corners("unsprung_mass_kg"),
        damping_n_s_per_m=t.corners("damping_n_s_per_m"),
        stiffness_n_per_m=t.corners("stiffness_n_per_m"),
        tyre_stiffness_n_per_m=t.corners("tyre_stiffness_n_per_m"),
        cg_to_front_axle_m=t.number("cg_to_front_axle_m"),
        cg_to_rear_axle_m=t.number("cg_to_rear_axle_m"),
        cg_to_left_side_m=t.number("cg_to_left_side_m"),
        cg_to_right_side_m=t.number("cg_to_right_side_m"),
        speed_m_per_s=t.number("speed_m_per_s"),
        gravity_m_per_s2=t.number("gravity_m_per_s2"),
    )
    t.check_unknown()
    return v


def _parse_schedule(t: _Table) -> FuzzySchedule:
    input_sets = t.triangles("input_sets")
    lambda_sets = t.triangles("lambda_sets")
    kd_sets = t.triangles("kd_sets")
    rules_raw = t.raw("rules")
    if not isinstance(rules_raw, dict):
        raise CalibrationError(f"'{t.path}.rules' must be a table: input set -> [lambda set, K_D set]")
    rules: dict[str, tuple[str, str]] = {}
    for name in input_sets:
        if name not in rules_raw:
            raise CalibrationError(f"'{t.path}.rules' has no rule for input set '{name}'")
        pair = rules_raw[name]
        if not isinstance(pair, list) or len(pair) != 2 or not all(isinstance(p, str) for p in pair):
            raise CalibrationError(f"'{t.path}.rules.{name}' must be [lambda set, K_D set], got {_show(pair)}")
        lam, kd = pair
        if lam not in lambda_sets:
            raise CalibrationError(f"'{t.path}.rules.{name}' names unknown lambda set '{lam}'")
        if kd not in kd_sets:
            raise CalibrationError(f"'{t.path}.rules.{name}' names unknown K_D set '{kd}'")
        rules[name] = (lam, kd)
    extra = sorted(set(rules_raw) - set(input_sets))
    if extra:
        raise CalibrationError(f"'{t.path}.rules.{extra[0]}' names an unknown input set")
    _check_input_partition(input_sets, f"{t.path}.input_sets")
    sched = FuzzySchedule(
        SF1_per_s=t.number("SF1_per_s"),
        SF2_KD=t.number("SF2_KD"),
        SF2_lambda=t.number("SF2_lambda"),
        input_sets=input_sets,
        lambda_sets=lambda_sets,
        kd_sets=kd_sets,
        rules=rules,
    )
    t.check_unknown()
    return sched


def _check_input_partition(sets: dict[str, Triangle], key: str) -> None:
    """Input sets must cover the normalised universe [-1, 1] (some set fires everywhere)."""
    for i in range(2001):
        x = -1.0 + i * 0.001
        if not any(_triangle_membership(x, tri) > 0.0 for tri in sets.values()):
            raise CalibrationError(f"'{key}' leaves input {x:+.3f} with no firing set")


def _triangle_membership(x: float, tri: Triangle) -> float:
    left, peak, right = tri
    if x < left or x > right:
        return 0.0
    if x <= peak:
        return 1.0 if peak == left else (x - left) / (peak - left)
    return 1.0 if right == peak else (right - x) / (right - peak)


def _parse_frac(t: _Table, vehicle: Vehicle) -> FracGains:
    gains = FracGains(
        reference_time_constant_s=t.number("reference_time_constant_s"),
        eps_d=t.number("eps_d"),
        eps_p=t.number("eps_p"),
        alpha1=t.number("alpha1"),
        gamma=t.number("gamma"),
        psi=t.number("psi"),
        B1=t.number("B1"),
        rho_hat_initial=t.number("rho_hat_initial"),
        rho_hat_max=t.number("rho_hat_max"),
        rho_hat_leakage_per_s=t.number("rho_hat_leakage_per_s"),
        sigma_integral_max_m=t.number("sigma_integral_max_m"),
        nominal_stiffness_n_per_m=t.corners_or("nominal_stiffness_n_per_m", "vehicle", vehicle.stiffness_n_per_m),
        nominal_damping_n_s_per_m=t.corners_or("nominal_damping_n_s_per_m", "vehicle", vehicle.damping_n_s_per_m),
        nominal_mass_kg=t.corners_or("nominal_mass_kg", "static-share", vehicle.static_sprung_share_kg()),
        constant_kd_n_s_per_m=t.number("constant_kd_n_s_per_m"),
        constant_lambda_per_s=t.number("constant_lambda_per_s"),
        schedule=_parse_schedule(t.table("schedule")),
    )
    if gains.rho_hat_initial > gains.rho_hat_max:
        raise CalibrationError(f"'frac.rho_hat_initial' = {gains.rho_hat_initial:g} must not exceed "
                               f"'frac.rho_hat_max' = {gains.rho_hat_max:g}")  # fmt: skip
    t.check_unknown()
    return gains


def _parse_flc(t: _Table) -> FlcParams:
    input_sets = t.triangles("input_sets")
    output_sets = t.triangles("output_sets")
    rules_raw = t.raw("rules")
    n = len(input_sets)
    if not isinstance(rules_raw, list) or len(rules_raw) != n:
        raise CalibrationError(f"'{t.path}.rules' must be a {n}x{n} table (rows e, columns de/dt)")
    rows: list[tuple[str, ...]] = []
    for i, row in enumerate(rules_raw):
        if not isinstance(row, list) or len(row) != n:
            raise CalibrationError(f"'{t.path}.rules[{i}]' must have {n} entries")
        for j, name in enumerate(row):
            if not isinstance(name, str):
                raise CalibrationError(f"'{t.path}.rules[{i}][{j}]' must name an output set, got {_show(name)}")
            if name not in output_sets:
                raise CalibrationError(f"'{t.path}.rules[{i}][{j}]' names unknown output set {name!r}")
        rows.append(tuple(row))
    _check_input_partition(input_sets, f"{t.path}.input_sets")
    flc = FlcParams(
        error_range_m=t.number("error_range_m"),
        error_rate_range_m_per_s=t.number("error_rate_range_m_per_s"),
        force_range_n=t.number("force_range_n"),
        rules=tuple(rows),
        input_sets=input_sets,
        output_sets=output_sets,
    )
    t.check_unknown()
    return flc


def parse_calibration(data: dict[str, Any], source: str = "<dict>", *, check_consumers: bool = True) -> Calibration:
    """Validate a decoded TOML document and build a :class:`Calibration`.

    Every value is checked against its row of :data:`~frac.calibration.limits.LIMITS` as it is
    read; then (``check_consumers``) every consumer's own check runs once
    (:mod:`frac.calibration.consumers`), so a calibration that passes runs in every command.
    """
    root = _Table(data, "")
    version = root.raw("schema_version")
    if isinstance(version, bool) or version != SCHEMA_VERSION:
        raise CalibrationError(f"'schema_version' must be {SCHEMA_VERSION}, got {version!r}")
    vehicle = _parse_vehicle(root.table("vehicle"))
    act_t = root.table("actuator")
    actuator = Actuator(force_limit_n=act_t.number("force_limit_n"))
    act_t.check_unknown()
    tim_t = root.table("timing")
    timing = Timing(control_rate_hz=tim_t.number("control_rate_hz"), plant_substeps=tim_t.integer("plant_substeps"))
    tim_t.check_unknown()
    sen_t = root.table("sensors")
    sensors = SensorRanges(
        deflection_range_m=sen_t.number("deflection_range_m"),
        deflection_rate_range_m_per_s=sen_t.number("deflection_rate_range_m_per_s"),
        velocity_range_m_per_s=sen_t.number("velocity_range_m_per_s"),
    )
    sen_t.check_unknown()
    frac = _parse_frac(root.table("frac"), vehicle)
    flc = _parse_flc(root.table("flc"))
    pid_t = root.table("pid")
    pid = PidParams(
        kp_n_per_m=pid_t.number("kp_n_per_m"),
        ki_n_per_m_s=pid_t.number("ki_n_per_m_s"),
        kd_n_s_per_m=pid_t.number("kd_n_s_per_m"),
        integral_limit_m_s=pid_t.number("integral_limit_m_s"),
    )
    pid_t.check_unknown()
    root.check_unknown()
    cal = Calibration(vehicle, actuator, timing, sensors, frac, flc, pid, source=source)
    if check_consumers:
        from frac.calibration.consumers import check_consumers as run_consumer_checks

        run_consumer_checks(cal)
    return cal


#: largest calibration file read, bytes (the default is 6 kB)
MAX_FILE_BYTES = 1 << 20


def load_calibration(path: str | Path | None = None) -> Calibration:
    """Load and validate a calibration TOML file (the packaged default when ``path`` is None).

    UTF-8 text, with or without a byte-order mark. Every problem is one :class:`CalibrationError`
    line starting with the file name.
    """
    p = Path(path) if path is not None else DEFAULT_CALIBRATION_PATH
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise CalibrationError(f"calibration file not found: {p}") from None
    except OSError as exc:
        raise CalibrationError(f"cannot read calibration file {p}: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise CalibrationError(f"{p}: larger than {MAX_FILE_BYTES >> 10} KiB: not a calibration file")
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark (some Windows editors write one) is not content
    except UnicodeDecodeError as exc:
        raise CalibrationError(
            f"{p}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}): save it as UTF-8"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CalibrationError(f"{p}: not valid TOML: {exc}") from None
    try:
        return parse_calibration(data, source=str(p))
    except CalibrationError as exc:
        raise CalibrationError(f"{p}: {exc}") from None
