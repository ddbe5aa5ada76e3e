"""Road profiles: the vertical displacement under each tyre as a function of time.

Every road is a :class:`Road` whose :meth:`Road.heights` maps an array of times
``t_s`` (shape ``(T,)``) to road heights in metres, shape ``(T, 4)``, columns FL, FR,
RL, RR (the calibration's corner order). Heights are zero before the event and
at ``t < 0``, so the car starts at rest in static equilibrium.

Roads of two kinds:

* **track roads** (``ramp``, ``bump``, ``pothole``, ``left-bump``, ``iso8608``)
  are fixed shapes along the ground. The front axle is at distance ``s = v t``;
  the rear axle runs over the same track at ``s - (a + b)``, i.e. it is delayed by
  ``Δt = (a + b) / v`` (paper eq. 35). Left and right tracks may differ.
* **time-signal roads** (``sine``, ``chirp``) are a test signal ``z(t)`` sent to the
  wheels in a chosen *excitation* pattern (heave, road-like, pitch, roll or a
  single wheel), for frequency responses.

Build roads by name with :func:`make_road`; :func:`road_options` lists each road's
options (name, unit, default, help) for the CLI. Bad names or options raise
:class:`RoadError` with a one-line message. Shapes, defaults and the reasons for
them are in ``docs/roads.md``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frac.calibration import Vehicle
from frac.corners import CORNERS
from frac.road_coherence import coherent_phase_offsets, isotropic_coherence

FloatArray = NDArray[np.float64]


class RoadError(ValueError):
    """A road name or road option that cannot be used; the message is one line."""


# ---------------------------------------------------------------------------
# Base classes


class Road(ABC):
    """A road under the four tyres of a car driving at a constant speed.

    Attributes:
        name: registry name (``"ramp"``, ``"iso8608"``, ...).
        speed_m_per_s: vehicle speed v, m/s.
        wheelbase_m: a + b, m.
        default_duration_s: recommended simulated time, s (event plus settling).
        options: the resolved option values the road was built with.
        transient: True for a single event that leaves the road level again (ramp, bump, pothole):
            only there does a residual deflection at the end mean "gap loss" (docs/metrics.md).
    """

    transient: bool = False

    def __init__(self, name: str, speed_m_per_s: float, wheelbase_m: float, options: Mapping[str, Any]) -> None:
        self.name = name
        self.speed_m_per_s = float(speed_m_per_s)
        self.wheelbase_m = float(wheelbase_m)
        self.options: dict[str, Any] = dict(options)

    @property
    def rear_delay_s(self) -> float:
        """Δt = (a + b) / v, s (paper eq. 35): how long the rear axle lags the front."""
        return self.wheelbase_m / self.speed_m_per_s

    @property
    @abstractmethod
    def default_duration_s(self) -> float:
        """Recommended simulation length, s."""

    @abstractmethod
    def heights(self, t_s: ArrayLike) -> FloatArray:
        """Road height under each tyre, m, shape ``(T, 4)`` (FL, FR, RL, RR) for times ``t_s`` (T,)."""

    def describe(self) -> str:
        """One line: name and resolved options, for logs and result files."""
        opts = ", ".join(f"{k}={v}" for k, v in self.options.items())
        return f"{self.name}({opts})"


def _as_times(t_s: ArrayLike) -> FloatArray:
    t = np.asarray(t_s, dtype=np.float64)
    if t.ndim != 1:
        raise RoadError(f"times must be a 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise RoadError("times must be finite")
    return t


class TrackRoad(Road):
    """A road fixed to the ground: two tracks (left, right) as functions of distance."""

    @abstractmethod
    def track_heights(self, s_m: FloatArray) -> FloatArray:
        """Heights of the left and right tracks, m, shape ``(N, 2)``, at distances ``s_m`` (N,).

        Distance is measured along the road from the front axle's position at t = 0;
        it must return 0 for ``s_m <= 0``.
        """

    def heights(self, t_s: ArrayLike) -> FloatArray:
        t = _as_times(t_s)
        s_front = self.speed_m_per_s * t
        both = self.track_heights(np.concatenate([s_front, s_front - self.wheelbase_m]))
        n = t.size
        out = np.empty((n, 4))
        out[:, 0:2] = both[:n]
        out[:, 2:4] = both[n:]
        return out


# ---------------------------------------------------------------------------
# Track roads


class RampRoad(TrackRoad):
    """The paper's "limited ramp" (figure 5): 0 up to ``height_m`` over ``rise_length_m``, then level."""

    transient = True

    def __init__(self, speed_m_per_s: float, wheelbase_m: float, options: Mapping[str, Any]) -> None:
        super().__init__("ramp", speed_m_per_s, wheelbase_m, options)
        self.height_m = float(options["height_m"])
        self.start_m = float(options["start_m"])
        self.rise_length_m = float(options["rise_length_m"])

    @property
    def default_duration_s(self) -> float:
        end_of_rise_rear_s = (self.start_m + self.rise_length_m + self.wheelbase_m) / self.speed_m_per_s
        return math.ceil(end_of_rise_rear_s + 4.0)

    def track_heights(self, s_m: FloatArray) -> FloatArray:
        z = self.height_m * np.clip((s_m - self.start_m) / self.rise_length_m, 0.0, 1.0)
        return np.column_stack([z, z])


class CosineEventRoad(TrackRoad):
    """A single raised-cosine event ``z = ±h (1 − cos(2π (s − s0) / L)) / 2`` on one or both tracks."""

    transient = True

    def __init__(
        self,
        name: str,
        speed_m_per_s: float,
        wheelbase_m: float,
        options: Mapping[str, Any],
        *,
        amplitude_m: float,
        on_left: bool,
        on_right: bool,
    ) -> None:
        super().__init__(name, speed_m_per_s, wheelbase_m, options)
        self.amplitude_m = amplitude_m
        self.start_m = float(options["start_m"])
        self.length_m = float(options["length_m"])
        self.on_left = on_left
        self.on_right = on_right

    @property
    def default_duration_s(self) -> float:
        end_rear_s = (self.start_m + self.length_m + self.wheelbase_m) / self.speed_m_per_s
        return math.ceil(end_rear_s + 4.0)

    def track_heights(self, s_m: FloatArray) -> FloatArray:
        x = (s_m - self.start_m) / self.length_m
        inside = (x >= 0.0) & (x <= 1.0)
        z = np.where(inside, 0.5 * self.amplitude_m * (1.0 - np.cos(2.0 * np.pi * x)), 0.0)
        return np.column_stack([z if self.on_left else np.zeros_like(z), z if self.on_right else np.zeros_like(z)])


# ISO 8608:2016 Table 1, geometric mean of each class: Gd(n0), m^3, n0 = 0.1 cycles/m.
ISO8608_CLASS_GD_N0_M3: dict[str, float] = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}
ISO8608_N0_CYCLES_PER_M = 0.1
_ISO8608_MAX_GRID_POINTS = 2**22  # 4.2 M points per track, 67 MB for both


def iso8608_psd_m3(n_cycles_per_m: ArrayLike, gd_n0_m3: float, waviness: float = 2.0) -> FloatArray:
    """One-sided displacement PSD Gd(n) = Gd(n0) (n / n0)^-w, m^3 (= m^2 per cycle/m)."""
    n = np.asarray(n_cycles_per_m, dtype=np.float64)
    return gd_n0_m3 * (n / ISO8608_N0_CYCLES_PER_M) ** (-waviness)


class Iso8608Road(TrackRoad):
    """Random road of an ISO 8608 class, left and right tracks coherent as on an isotropic surface.

    Generation: each track is a sum of cosines ``Σ A_k cos(2π n_k s + φ_k)`` over the
    spatial frequencies ``n_k = k / L`` inside ``[n_min, n_max]``, with
    ``A_k = sqrt(2 Gd(n_k) Δn)`` (so the one-sided PSD equals Gd in every bin) and
    uniform phases ``φ_k`` drawn from ``numpy.random.default_rng(seed)`` (left first,
    then right). ``coherence = "isotropic"`` turns the right draws into phase offsets so
    the cross-spectrum is ``ρ(n) Gd(n)`` of :func:`frac.road_coherence.isotropic_coherence`
    for ``track_width_m``; ``"independent"`` uses them as independent phases. The sum is
    evaluated once by an inverse real FFT on a grid of ``ds = 1 / (20 n_max)`` m and
    linearly interpolated; the profile repeats after ``length_m``. A raised-cosine fade-in
    over ``fade_in_m`` starts it from 0.
    """

    def __init__(self, speed_m_per_s: float, wheelbase_m: float, options: Mapping[str, Any]) -> None:
        super().__init__("iso8608", speed_m_per_s, wheelbase_m, options)
        self.road_class = str(options["road_class"])
        self.gd_n0_m3 = ISO8608_CLASS_GD_N0_M3[self.road_class]
        self.waviness = float(options["waviness"])
        self.n_min = float(options["n_min_cycles_per_m"])
        self.n_max = float(options["n_max_cycles_per_m"])
        self.fade_in_m = float(options["fade_in_m"])
        self.seed = int(options["seed"])
        self.coherence = str(options["coherence"])
        self.track_width_m = float(options["track_width_m"])
        if self.n_max <= self.n_min:
            raise RoadError(f"iso8608: n_max_cycles_per_m ({self.n_max}) must exceed n_min_cycles_per_m ({self.n_min})")
        requested_length = float(options["length_m"])
        if requested_length * self.n_min < 4.0:
            raise RoadError(
                f"iso8608: length_m must be >= 4 / n_min_cycles_per_m = {4.0 / self.n_min:.0f} m to resolve the band"
            )
        ds = 1.0 / (20.0 * self.n_max)
        n_points = int(2 ** math.ceil(math.log2(requested_length / ds)))
        if n_points > _ISO8608_MAX_GRID_POINTS:
            raise RoadError(
                f"iso8608: length_m x 20 n_max_cycles_per_m needs {n_points} grid points, "
                f"more than {_ISO8608_MAX_GRID_POINTS}; shorten length_m or lower n_max_cycles_per_m"
            )
        self.grid_step_m = ds
        self.length_m = n_points * ds
        self._tracks = self._synthesise(n_points, ds)

    @property
    def default_duration_s(self) -> float:
        return 10.0

    @property
    def profile_variance_m2(self) -> float:
        """Variance of each track without fade-in: Σ A_k² / 2 (= ∫ Gd dn over the band), m²."""
        k = np.arange(1, self._tracks.shape[0] // 2)
        n = k / self.length_m
        in_band = (n >= self.n_min) & (n <= self.n_max)
        return float(np.sum(iso8608_psd_m3(n[in_band], self.gd_n0_m3, self.waviness)) / self.length_m)

    def _synthesise(self, n_points: int, ds: float) -> FloatArray:
        rng = np.random.default_rng(self.seed)
        k = np.arange(n_points // 2 + 1)
        n = k / (n_points * ds)
        in_band = (n >= self.n_min) & (n <= self.n_max) & (k > 0) & (k < n_points // 2)
        dn = 1.0 / (n_points * ds)
        amplitude = np.zeros(k.size)
        amplitude[in_band] = np.sqrt(2.0 * iso8608_psd_m3(n[in_band], self.gd_n0_m3, self.waviness) * dn)
        tracks = np.empty((n_points + 1, 2))
        left_phase = np.zeros(k.size)
        for side in range(2):
            phase = rng.uniform(0.0, 2.0 * np.pi, size=k.size)
            if side == 0:
                left_phase = phase
            elif self.coherence == "isotropic":
                rho = isotropic_coherence(n, self.track_width_m, self.waviness)
                phase = left_phase + coherent_phase_offsets(rho, phase)
            spectrum = 0.5 * n_points * amplitude * np.exp(1j * phase)
            profile = np.fft.irfft(spectrum, n=n_points)
            tracks[:n_points, side] = profile
            tracks[n_points, side] = profile[0]  # closes the period for interpolation
        return tracks

    def track_heights(self, s_m: FloatArray) -> FloatArray:
        s_wrapped = np.mod(s_m, self.length_m)
        position = s_wrapped / self.grid_step_m
        index = np.minimum(position.astype(np.int64), self._tracks.shape[0] - 2)
        frac = (position - index)[:, None]
        z = (1.0 - frac) * self._tracks[index] + frac * self._tracks[index + 1]
        fade = _raised_cosine_rise(s_m / self.fade_in_m) if self.fade_in_m > 0.0 else (s_m > 0.0) * 1.0
        return z * fade[:, None]


# ---------------------------------------------------------------------------
# Time-signal roads

EXCITATIONS = ("heave", "road", "pitch", "roll", "wheel")


class TimeSignalRoad(Road):
    """A test signal z(t) (zero for t < 0) sent to the wheels in an excitation pattern.

    ``heave``: all four wheels z(t). ``road``: front z(t), rear z(t − Δt).
    ``pitch``: front z(t), rear −z(t). ``roll``: left z(t), right −z(t).
    ``wheel``: only the corner named by the ``wheel`` option.
    """

    def __init__(self, name: str, speed_m_per_s: float, wheelbase_m: float, options: Mapping[str, Any]) -> None:
        super().__init__(name, speed_m_per_s, wheelbase_m, options)
        self.excitation = str(options["excitation"])
        self.wheel = str(options["wheel"])

    @abstractmethod
    def signal(self, t_s: FloatArray) -> FloatArray:
        """The test signal z(t), m; 0 for t < 0."""

    def heights(self, t_s: ArrayLike) -> FloatArray:
        t = _as_times(t_s)
        z = self.signal(t)
        out = np.zeros((t.size, 4))
        if self.excitation == "heave":
            out[:] = z[:, None]
        elif self.excitation == "road":
            out[:, 0:2] = z[:, None]
            out[:, 2:4] = self.signal(t - self.rear_delay_s)[:, None]
        elif self.excitation == "pitch":
            out[:, 0:2] = z[:, None]
            out[:, 2:4] = -z[:, None]
        elif self.excitation == "roll":
            out[:, [0, 2]] = z[:, None]
            out[:, [1, 3]] = -z[:, None]
        else:  # "wheel"
            out[:, CORNERS.index(self.wheel)] = z
        return out


def _raised_cosine_rise(x: FloatArray) -> FloatArray:
    """0 for x <= 0, (1 − cos(π x)) / 2 on [0, 1], 1 for x >= 1."""
    return 0.5 * (1.0 - np.cos(np.pi * np.clip(x, 0.0, 1.0)))


class SineRoad(TimeSignalRoad):
    """Sine dwell ``A sin(2π f t)`` with a raised-cosine amplitude onset over ``onset_periods``."""

    def __init__(self, speed_m_per_s: float, wheelbase_m: float, options: Mapping[str, Any]) -> None:
        super().__init__("sine", speed_m_per_s, wheelbase_m, options)
        self.frequency_hz = float(options["frequency_hz"])
        self.amplitude_m = float(options["amplitude_m"])
        self.onset_s = float(options["onset_periods"]) / self.frequency_hz

    @property
    def default_duration_s(self) -> float:
        return self.onset_s + max(6.0, 12.0 / self.frequency_hz)

    def signal(self, t_s: FloatArray) -> FloatArray:
        envelope = _raised_cosine_rise(t_s / self.onset_s) if self.onset_s > 0 else (t_s >= 0).astype(np.float64)
        return self.amplitude_m * envelope * np.sin(2.0 * np.pi * self.frequency_hz * t_s)


class ChirpRoad(TimeSignalRoad):
    """Swept sine from f0 to f1 over ``sweep_s`` (log or linear), amplitude A, tapered ends.

    The amplitude rises over the first period of f0 and falls over the last period
    of f1 with raised cosines, so the wheels start and end at rest.
    """

    def __init__(self, speed_m_per_s: float, wheelbase_m: float, options: Mapping[str, Any]) -> None:
        super().__init__("chirp", speed_m_per_s, wheelbase_m, options)
        self.f0_hz = float(options["f0_hz"])
        self.f1_hz = float(options["f1_hz"])
        self.sweep_s = float(options["sweep_s"])
        self.amplitude_m = float(options["amplitude_m"])
        self.sweep = str(options["sweep"])
        if self.f1_hz <= self.f0_hz:
            raise RoadError(f"chirp: f1_hz ({self.f1_hz}) must exceed f0_hz ({self.f0_hz})")
        if self.sweep_s * self.f0_hz < 2.0:
            raise RoadError("chirp: sweep_s must hold at least 2 periods of f0_hz")

    @property
    def default_duration_s(self) -> float:
        return self.sweep_s + 3.0

    def instantaneous_frequency_hz(self, t_s: FloatArray) -> FloatArray:
        """f(t) during the sweep, Hz (clamped to [f0, f1] outside it)."""
        x = np.clip(t_s / self.sweep_s, 0.0, 1.0)
        if self.sweep == "log":
            return self.f0_hz * (self.f1_hz / self.f0_hz) ** x
        return self.f0_hz + (self.f1_hz - self.f0_hz) * x

    def signal(self, t_s: FloatArray) -> FloatArray:
        t = np.clip(t_s, 0.0, self.sweep_s)
        if self.sweep == "log":
            ratio = math.log(self.f1_hz / self.f0_hz)
            phase = 2.0 * np.pi * self.f0_hz * self.sweep_s / ratio * np.expm1(ratio * t / self.sweep_s)
        else:
            phase = 2.0 * np.pi * (self.f0_hz * t + 0.5 * (self.f1_hz - self.f0_hz) * t**2 / self.sweep_s)
        envelope = _raised_cosine_rise(t_s * self.f0_hz) * _raised_cosine_rise((self.sweep_s - t_s) * self.f1_hz)
        return self.amplitude_m * envelope * np.sin(phase)


# ---------------------------------------------------------------------------
# Registry and options


@dataclass(frozen=True)
class RoadOption:
    """One road option as the CLI lists it.

    ``kind`` is ``"float"``, ``"int"`` or ``"choice"``; ``default`` None means
    "from the calibration" (only for ``speed_m_per_s`` and ``track_width_m``). ``minimum`` is an
    inclusive lower bound, ``positive`` requires > 0.
    """

    name: str
    unit: str
    default: Any
    help: str
    kind: str = "float"
    choices: tuple[str, ...] = ()
    positive: bool = False
    minimum: float | None = None


_SPEED = RoadOption(
    "speed_m_per_s", "m/s", None, "vehicle speed v (default: the calibration's vehicle.speed_m_per_s)", positive=True
)
_START = RoadOption("start_m", "m", 10.0, "distance from the front axle's start to the event", minimum=0.0)
_EXCITATION = RoadOption(
    "excitation",
    "",
    "heave",
    "heave: 4 wheels in phase; road: rear delayed by (a+b)/v; pitch: front/rear anti-phase; "
    "roll: left/right anti-phase; wheel: one corner",
    kind="choice",
    choices=EXCITATIONS,
)
_WHEEL = RoadOption("wheel", "", "FL", "corner driven when excitation = wheel", kind="choice", choices=CORNERS)

ROAD_OPTIONS: dict[str, tuple[RoadOption, ...]] = {
    "ramp": (
        _SPEED,
        RoadOption("height_m", "m", 0.05, "level change h after the ramp (negative: ramp down)"),
        _START,
        RoadOption("rise_length_m", "m", 5.0, "horizontal length over which the road rises to h", positive=True),
    ),
    "bump": (
        _SPEED,
        RoadOption("height_m", "m", 0.05, "bump height", positive=True),
        RoadOption("length_m", "m", 5.0, "bump length along the road", positive=True),
        _START,
    ),
    "pothole": (
        _SPEED,
        RoadOption("depth_m", "m", 0.04, "pothole depth (positive number)", positive=True),
        RoadOption("length_m", "m", 1.0, "pothole length along the road", positive=True),
        _START,
    ),
    "left-bump": (
        _SPEED,
        RoadOption("height_m", "m", 0.05, "bump height, left track only", positive=True),
        RoadOption("length_m", "m", 5.0, "bump length along the road", positive=True),
        _START,
    ),
    "iso8608": (
        _SPEED,
        RoadOption(
            "road_class", "", "C", "ISO 8608 class (Gd(n0) = 16e-6 m^3 x 4^k for A..H)", kind="choice",
            choices=tuple(ISO8608_CLASS_GD_N0_M3),
        ),
        RoadOption("seed", "", 0, "random seed of the phases (left and right tracks drawn in turn)", kind="int"),
        RoadOption("waviness", "1", 2.0, "PSD exponent w in Gd(n0) (n/n0)^-w", positive=True),
        RoadOption("n_min_cycles_per_m", "cycles/m", 0.011, "lowest spatial frequency (wavelength 90 m)",
                   positive=True),
        RoadOption("n_max_cycles_per_m", "cycles/m", 2.83, "highest spatial frequency (wavelength 0.35 m)",
                   positive=True),
        RoadOption("fade_in_m", "m", 10.0, "raised-cosine fade-in length so the car starts at rest", minimum=0.0),
        RoadOption("length_m", "m", 2000.0, "generated profile length; the road repeats after it", positive=True),
        RoadOption("coherence", "", "isotropic", "left/right tracks: isotropic surface (Dodds & Robson) or "
                   "independent", kind="choice", choices=("isotropic", "independent")),
        RoadOption("track_width_m", "m", None, "distance between the left and right tracks (default: the "
                   "calibration's c + d)", minimum=0.0),
    ),
    "sine": (
        _SPEED,
        RoadOption("frequency_hz", "Hz", 1.0, "dwell frequency f", positive=True),
        RoadOption("amplitude_m", "m", 0.01, "displacement amplitude A", positive=True),
        RoadOption("onset_periods", "periods", 2.0, "raised-cosine amplitude onset length", minimum=0.0),
        _EXCITATION,
        _WHEEL,
    ),
    "chirp": (
        _SPEED,
        RoadOption("f0_hz", "Hz", 0.5, "start frequency", positive=True),
        RoadOption("f1_hz", "Hz", 20.0, "end frequency", positive=True),
        RoadOption("sweep_s", "s", 30.0, "sweep duration T", positive=True),
        RoadOption("amplitude_m", "m", 0.005, "displacement amplitude A", positive=True),
        RoadOption("sweep", "", "log", "log: constant time per octave; linear: constant Hz per second", kind="choice",
                   choices=("log", "linear")),
        _EXCITATION,
        _WHEEL,
    ),
}

ROAD_SUMMARIES: dict[str, str] = {
    "ramp": "paper figure 5 limited ramp: rise to h and stay (suspension gap loss)",
    "bump": "raised-cosine bump on both tracks",
    "pothole": "raised-cosine pothole on both tracks",
    "left-bump": "raised-cosine bump on the left track only (roll)",
    "iso8608": "random road of an ISO 8608 class, left/right coherent as an isotropic surface",
    "sine": "sine dwell at one frequency (frequency response at a stated amplitude)",
    "chirp": "swept sine f0 -> f1 (frequency response from one sweep)",
}

ROAD_NAMES: tuple[str, ...] = tuple(ROAD_OPTIONS)


def road_options(name: str) -> tuple[RoadOption, ...]:
    """The options of road ``name`` (raises :class:`RoadError` for an unknown road)."""
    _check_name(name)
    return ROAD_OPTIONS[name]


def _check_name(name: str) -> None:
    if name not in ROAD_OPTIONS:
        raise RoadError(f"unknown road '{name}' (known: {', '.join(ROAD_NAMES)})")


def _coerce(road: str, spec: RoadOption, value: Any) -> Any:
    where = f"road '{road}' option '{spec.name}'"
    if spec.kind == "choice":
        text = str(value)
        if spec.name == "road_class":
            text = text.upper()
        if text not in spec.choices:
            raise RoadError(f"{where} must be one of {', '.join(spec.choices)}, got {value!r}")
        return text
    if spec.kind == "int":
        if isinstance(value, bool):
            raise RoadError(f"{where} must be an integer, got {value!r}")
        try:
            number = int(value) if not isinstance(value, float) or value.is_integer() else None
        except (TypeError, ValueError):
            number = None
        if number is None:
            raise RoadError(f"{where} must be an integer, got {value!r}")
        return number
    if isinstance(value, bool):
        raise RoadError(f"{where} must be a number in {spec.unit or 'no unit'}, got {value!r}")
    try:
        number_f = float(value)
    except (TypeError, ValueError):
        raise RoadError(f"{where} must be a number in {spec.unit or 'no unit'}, got {value!r}") from None
    if not math.isfinite(number_f):
        raise RoadError(f"{where} must be finite, got {value!r}")
    if spec.positive and number_f <= 0.0:
        raise RoadError(f"{where} must be > 0 {spec.unit}, got {value!r}".replace("  ", " "))
    if spec.minimum is not None and number_f < spec.minimum:
        raise RoadError(f"{where} must be >= {spec.minimum} {spec.unit}, got {value!r}".replace("  ", " "))
    return number_f


def resolve_road_options(name: str, vehicle: Vehicle, options: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults filled in, values checked and converted (strings from a CLI are accepted)."""
    _check_name(name)
    specs = {spec.name: spec for spec in ROAD_OPTIONS[name]}
    unknown = sorted(set(options) - set(specs))
    if unknown:
        raise RoadError(f"road '{name}' has no option '{unknown[0]}' (options: {', '.join(specs)})")
    resolved: dict[str, Any] = {}
    for key, spec in specs.items():
        value = options.get(key, spec.default)
        if value is None and key == "speed_m_per_s":
            value = vehicle.speed_m_per_s
        if value is None and key == "track_width_m":
            value = vehicle.cg_to_left_side_m + vehicle.cg_to_right_side_m
        resolved[key] = _coerce(name, spec, value)
    return resolved


_Builder = Callable[[float, float, Mapping[str, Any]], Road]

_BUILDERS: dict[str, _Builder] = {
    "ramp": RampRoad,
    "bump": lambda v, wb, o: CosineEventRoad(
        "bump", v, wb, o, amplitude_m=float(o["height_m"]), on_left=True, on_right=True
    ),
    "pothole": lambda v, wb, o: CosineEventRoad(
        "pothole", v, wb, o, amplitude_m=-float(o["depth_m"]), on_left=True, on_right=True
    ),
    "left-bump": lambda v, wb, o: CosineEventRoad(
        "left-bump", v, wb, o, amplitude_m=float(o["height_m"]), on_left=True, on_right=False
    ),
    "iso8608": Iso8608Road,
    "sine": SineRoad,
    "chirp": ChirpRoad,
}


def make_road(name: str, vehicle: Vehicle, **options: Any) -> Road:
    """Build road ``name`` for ``vehicle`` (speed and a + b); options as in :func:`road_options`.

    >>> from frac.calibration import load_calibration
    >>> road = make_road("ramp", load_calibration().vehicle, height_m=0.08)
    >>> road.heights([0.0, 10.0]).shape
    (2, 4)
    """
    resolved = resolve_road_options(name, vehicle, options)
    return _BUILDERS[name](resolved["speed_m_per_s"], vehicle.wheelbase_m, resolved)
