"""``frac frf``: frequency responses of the closed loop by sine dwell (paper figures 11-15).

Nonlinear controllers have no transfer function, so the response is *measured*: one
sine-dwell simulation per frequency, at a stated road amplitude, and the gain and phase of
each output over the road input are fitted on the steady-state part
(:func:`frac.frf.estimators.sine_dwell`). Every dwell is one car of a batch
(:func:`frac.simulate.simulate`): all excitations, frequencies and payloads of a controller
run together, in a few batches of similar length (a 20 Hz dwell needs far fewer seconds than
a 0.5 Hz one).

Three excitations, each exciting the motions the paper plots:

* ``heave`` (all four wheels in phase): bounce, bounce acceleration, tyre loads (figs. 11, 13, 15);
* ``pitch`` (front and rear in anti-phase): pitch acceleration (fig. 12a);
* ``roll`` (left and right in anti-phase): roll acceleration (fig. 12b).

The input is the road height under the front-left wheel; the phase is the output's lead over
it (negative = lag).

Frequencies (:mod:`frac.frf.grid`): a log skeleton, points across the passive car's modes, then
``passes`` refinements where neighbouring points differ by more than ``max_step_db`` /
``max_step_deg``.

Amplitude: a dwell is only meaningful at a stated amplitude. The default, 10 mm at
0.5 Hz falling to keep road *velocity* at or below 0.1 m/s at high frequency
(``A(f) = min(A0, v_max / (2πf))``), keeps every controller inside the ±4000 N limit and
the suspension inside its working space, like a road of moderate quality.

Payload (figure 15): ``payloads_kg`` adds a point mass at the centre of gravity of the plant
(:class:`frac.plant.Imperfections`); the controller is not told.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from frac.calibration import Calibration
from frac.corners import CORNERS
from frac.frf.estimators import SineDwellEstimate, sine_dwell
from frac.frf.grid import adaptive_start_grid, log_grid, merge, refinement_points
from frac.plant import Imperfections
from frac.resources import Estimate, Limits
from frac.road import make_road
from frac.simulate import ProgressCallback, estimate_simulation, simulate

EXCITATION_OUTPUTS: dict[str, dict[str, str]] = {
    "heave": {
        "bounce_m": "body bounce / road (m/m)",
        "bounce_acc_m_s2": "body acceleration / road (m/s² per m)",
        **{f"dynamic_tyre_force_n_{c}": f"dynamic tyre load {c} / road (N/m)" for c in CORNERS},
    },
    "pitch": {"pitch_acc_rad_s2": "pitch acceleration / road (rad/s² per m)"},
    "roll": {"roll_acc_rad_s2": "roll acceleration / road (rad/s² per m)"},
}
EXCITATIONS = tuple(EXCITATION_OUTPUTS)
#: dwells whose durations differ by at most this factor share a batch
BATCH_DURATION_RATIO = 1.5


def default_frequencies_hz(f_min: float = 0.5, f_max: float = 20.0, per_octave: int = 4) -> np.ndarray:
    """Logarithmically spaced frequencies, ``per_octave`` points per octave, endpoints included."""
    return log_grid(f_min, f_max, per_octave)


#: the signals a sine dwell records (the outputs of EXCITATION_OUTPUTS and the road)
RECORDED = (
    "bounce_m", "bounce_acc_m_s2", "pitch_acc_rad_s2", "roll_acc_rad_s2", "dynamic_tyre_force_n", "road_height_m"
)  # fmt: skip
SETTLE_S = 4.0
PERIODS = 6


def dwell_amplitude_m(f_hz: float, amplitude_m: float, max_road_velocity_m_s: float) -> float:
    """Road amplitude at ``f_hz``: ``min(amplitude_m, v_max / (2π f))``."""
    return min(amplitude_m, max_road_velocity_m_s / (2 * math.pi * f_hz))


@dataclass(frozen=True)
class DwellSettings:
    """How each dwell is run: road amplitude law, settling time, periods fitted."""

    amplitude_m: float = 0.01
    max_road_velocity_m_s: float = 0.1
    settle_s: float = SETTLE_S
    periods: int = PERIODS

    def duration_s(self, f_hz: float) -> float:
        return self.settle_s + self.periods / f_hz


@dataclass(frozen=True)
class DwellCase:
    """One car of a dwell batch: an excitation pattern at one frequency, with a payload."""

    excitation: str
    frequency_hz: float
    payload_kg: float = 0.0


@dataclass
class FrequencyResponse:
    """Gains and phases per output (arrays over ``frequencies_hz``, ascending) of one controller and excitation."""

    controller: str
    excitation: str
    frequencies_hz: np.ndarray
    amplitudes_m: np.ndarray
    gains: dict[str, np.ndarray]
    distortion: dict[str, np.ndarray]
    phases_rad: dict[str, np.ndarray] = field(default_factory=dict)
    payload_kg: float = 0.0

    def gain_db(self, output: str) -> np.ndarray:
        """Gain in dB re 1 (output unit per metre of road)."""
        return np.asarray(20.0 * np.log10(np.maximum(self.gains[output], 1e-300)))

    def phase_deg(self, output: str) -> np.ndarray:
        """Phase lead over the road input, degrees, unwrapped along frequency and started in (−180, 180]."""
        return np.asarray(np.degrees(np.unwrap(self.phases_rad[output])))

    def as_dict(self) -> dict[str, object]:
        """JSON-ready: frequencies, amplitudes, and per output gain, gain in dB, phase in degrees, distortion."""
        return {
            "controller": self.controller,
            "excitation": self.excitation,
            "payload_kg": self.payload_kg,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "amplitudes_m": self.amplitudes_m.tolist(),
            "outputs": {
                name: {
                    "gain_unit": gain_unit(self.excitation, name),
                    "gain": g.tolist(),
                    "gain_db": self.gain_db(name).tolist(),
                    "phase_deg": self.phase_deg(name).tolist() if name in self.phases_rad else None,
                    "distortion": self.distortion[name].tolist(),
                }
                for name, g in self.gains.items()
            },
        }


def gain_unit(excitation: str, output: str) -> str:
    """Unit of ``output``'s gain: output unit per metre of road (``bounce_m``: m/m), from EXCITATION_OUTPUTS."""
    text = EXCITATION_OUTPUTS.get(excitation, {}).get(output, "")
    return text[text.rfind("(") + 1 : -1] if text.endswith(")") and "(" in text else "per m of road"


def _check(excitation: str) -> None:
    if excitation not in EXCITATION_OUTPUTS:
        raise ValueError(f"unknown excitation {excitation!r}; choose from {', '.join(EXCITATION_OUTPUTS)}")


def _batches(cases: Sequence[DwellCase], settings: DwellSettings) -> list[list[int]]:
    """Case indices grouped, highest frequency first, so that a batch's dwells differ in length by ≤ the ratio."""
    order = sorted(range(len(cases)), key=lambda i: -cases[i].frequency_hz)
    groups: list[list[int]] = []
    for i in order:
        d = settings.duration_s(cases[i].frequency_hz)
        if groups and d <= BATCH_DURATION_RATIO * settings.duration_s(cases[groups[-1][0]].frequency_hz):
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def _estimate(result: object, car: int, case: DwellCase, settings: DwellSettings) -> dict[str, SineDwellEstimate]:
    t = result.t_s  # type: ignore[attr-defined]
    signals = result.signals  # type: ignore[attr-defined]
    u = signals["road_height_m"][:, car, 0]
    out: dict[str, SineDwellEstimate] = {}
    for name in EXCITATION_OUTPUTS[case.excitation]:
        if name.startswith("dynamic_tyre_force_n_"):
            y = signals["dynamic_tyre_force_n"][:, car, CORNERS.index(name.rsplit("_", 1)[1])]
        else:
            y = signals[name][:, car]
        out[name] = sine_dwell(t, u, y, case.frequency_hz, steady_from_s=settings.settle_s)
    return out


def run_dwells(
    cal: Calibration,
    controller: str,
    cases: Sequence[DwellCase],
    settings: DwellSettings = DwellSettings(),
    *,
    progress: ProgressCallback | None = None,
    limits: Limits | None = None,
) -> list[dict[str, SineDwellEstimate]]:
    """The sine-dwell estimate of every output of each case's excitation, one car per case, few batches.

    ``limits``: memory and time of each batch (:mod:`frac.resources`; default: the defaults)."""
    for c in cases:
        _check(c.excitation)
    estimates: list[dict[str, SineDwellEstimate]] = [{} for _ in cases]
    groups = _batches(cases, settings)
    weights = [len(g) * settings.duration_s(cases[g[-1]].frequency_hz) for g in groups]
    done = 0.0
    for group, weight in zip(groups, weights, strict=True):
        members = [cases[i] for i in group]
        roads = [
            make_road(
                "sine",
                cal.vehicle,
                frequency_hz=c.frequency_hz,
                excitation=c.excitation,
                amplitude_m=dwell_amplitude_m(c.frequency_hz, settings.amplitude_m, settings.max_road_velocity_m_s),
            )
            for c in members
        ]
        variants = [Imperfections(payload_kg=c.payload_kg) for c in members]
        step = _scaled_progress(progress, done, weight / sum(weights))
        result = simulate(
            cal,
            controller,
            roads,
            settings.duration_s(members[-1].frequency_hz),
            imperfections=variants,
            record=RECORDED,
            record_diagnostics=False,
            progress=step,
            limits=limits,
        )
        for car, i in enumerate(group):
            estimates[i] = _estimate(result, car, cases[i], settings)
        done += weight / sum(weights)
    return estimates


def _scaled_progress(progress: ProgressCallback | None, start: float, span: float) -> ProgressCallback | None:
    if progress is None:
        return None
    report: Callable[[float], None] = progress
    return lambda fraction: report(min(1.0, start + span * fraction) if fraction < 1.0 else start + span)


def _response(
    controller: str,
    excitation: str,
    payload: float,
    points: dict[float, dict[str, SineDwellEstimate]],
    settings: DwellSettings,
) -> FrequencyResponse:
    freqs = np.array(sorted(points), dtype=np.float64)
    names = list(EXCITATION_OUTPUTS[excitation])
    return FrequencyResponse(
        controller=controller,
        excitation=excitation,
        frequencies_hz=freqs,
        amplitudes_m=np.array(
            [dwell_amplitude_m(f, settings.amplitude_m, settings.max_road_velocity_m_s) for f in freqs]
        ),
        gains={n: np.array([points[f][n].gain for f in freqs]) for n in names},
        distortion={n: np.array([points[f][n].output_distortion for f in freqs]) for n in names},
        phases_rad={n: np.array([points[f][n].phase_rad for f in freqs]) for n in names},
        payload_kg=payload,
    )


def _curve_keys(excitations: Sequence[str], payloads_kg: Sequence[float]) -> list[tuple[str, float]]:
    for e in excitations:
        _check(e)
    return [(e, float(p)) for p in payloads_kg for e in excitations]


def _start_grids(
    cal: Calibration,
    keys: Sequence[tuple[str, float]],
    f_min_hz: float,
    f_max_hz: float,
    per_octave: float,
    refine_modes: bool,
) -> dict[tuple[str, float], np.ndarray]:
    return {
        k: adaptive_start_grid(
            cal, f_min_hz, f_max_hz, per_octave, refine_modes=refine_modes, imperfections=Imperfections(payload_kg=k[1])
        )
        for k in keys
    }


def estimate_first_pass(
    cal: Calibration,
    excitations: Sequence[str],
    *,
    f_min_hz: float = 0.5,
    f_max_hz: float = 20.0,
    per_octave: float = 6.0,
    payloads_kg: Sequence[float] = (0.0,),
    refine_modes: bool = True,
    settings: DwellSettings = DwellSettings(),
) -> tuple[int, Estimate]:
    """Points per curve (the most of any curve) and needs of pass 0 of :func:`measure_frequency_responses`
    for one controller: memory of its largest batch, time of all its batches (refinement passes add to it)."""
    keys = _curve_keys(excitations, payloads_kg)
    grids = _start_grids(cal, keys, f_min_hz, f_max_hz, per_octave, refine_modes)
    cases = [DwellCase(k[0], float(f), k[1]) for k in keys for f in grids[k]]
    batches = [
        estimate_simulation(cal, settings.duration_s(cases[g[-1]].frequency_hz), len(g), len(g), RECORDED, False)
        for g in _batches(cases, settings)
    ]
    largest = max(batches, key=lambda e: e.ram_bytes)
    need = Estimate(
        what=f"the first pass of {len(cases)} sine dwells in {len(batches)} batch(es)", n_steps=largest.n_steps,
        n_cars=len(cases), recorded_bytes=largest.recorded_bytes, road_bytes=largest.road_bytes,
        other_bytes=largest.other_bytes, seconds=sum(e.seconds for e in batches),
    )  # fmt: skip
    return max(len(g) for g in grids.values()), need


def measure_frequency_responses(
    cal: Calibration,
    controller: str,
    excitations: Sequence[str] = EXCITATIONS,
    *,
    f_min_hz: float = 0.5,
    f_max_hz: float = 20.0,
    per_octave: float = 6.0,
    payloads_kg: Sequence[float] = (0.0,),
    refine_modes: bool = True,
    passes: int = 1,
    max_step_db: float = 1.0,
    max_step_deg: float = 10.0,
    settings: DwellSettings = DwellSettings(),
    progress: ProgressCallback | None = None,
    limits: Limits | None = None,
) -> dict[tuple[str, float], FrequencyResponse]:
    """Responses of ``controller`` for every (excitation, payload) on an adaptive grid (:mod:`frac.frf.grid`).

    Pass 0 measures the log skeleton plus the points across the passive modes (of the car with
    that payload); each further pass measures the midpoints where the previous curves step by
    more than ``max_step_db`` or ``max_step_deg``. Each pass is one :func:`run_dwells` call for all
    curves together. Returns ``{(excitation, payload_kg): FrequencyResponse}``. ``limits`` bound each
    batch's memory and time (:mod:`frac.resources`).
    """
    keys = _curve_keys(excitations, payloads_kg)
    points: dict[tuple[str, float], dict[float, dict[str, SineDwellEstimate]]] = {k: {} for k in keys}
    todo = _start_grids(cal, keys, f_min_hz, f_max_hz, per_octave, refine_modes)
    for n in range(passes + 1):
        cases = [DwellCase(k[0], float(f), k[1]) for k in keys for f in todo[k]]
        if not cases:
            break
        step = _scaled_progress(progress, n / (passes + 1), 1.0 / (passes + 1))
        estimates = run_dwells(cal, controller, cases, settings, progress=step, limits=limits)
        for case, est in zip(cases, estimates, strict=True):
            points[(case.excitation, case.payload_kg)][case.frequency_hz] = est
        if n == passes:
            break
        for k in keys:
            fr = _response(controller, k[0], k[1], points[k], settings)
            new = refinement_points(
                fr.frequencies_hz, fr.gains, fr.phases_rad, max_step_db=max_step_db, max_step_deg=max_step_deg
            )
            todo[k] = np.setdiff1d(merge(fr.frequencies_hz, new), fr.frequencies_hz)
    if progress is not None:
        progress(1.0)
    return {k: _response(controller, k[0], k[1], points[k], settings) for k in keys}


def measure_frequency_response(
    cal: Calibration,
    controller: str,
    excitation: str,
    frequencies_hz: Sequence[float] | np.ndarray,
    *,
    amplitude_m: float = 0.01,
    max_road_velocity_m_s: float = 0.1,
    settle_s: float = SETTLE_S,
    periods: int = PERIODS,
    payload_kg: float = 0.0,
    progress: ProgressCallback | None = None,
    limits: Limits | None = None,
) -> FrequencyResponse:
    """Sine-dwell gains and phases of the outputs of ``excitation`` for ``controller`` on the given frequencies."""
    _check(excitation)
    settings = DwellSettings(amplitude_m, max_road_velocity_m_s, settle_s, periods)
    freqs = [float(f) for f in np.asarray(frequencies_hz, dtype=np.float64)]
    cases = [DwellCase(excitation, f, payload_kg) for f in freqs]
    estimates = run_dwells(cal, controller, cases, settings, progress=progress, limits=limits)
    return _response(controller, excitation, payload_kg, dict(zip(freqs, estimates, strict=True)), settings)


#: the road-holding heave dwell of issue 9 (docs/control-law.md §6): 1 Hz (the body) and 6-13 Hz in
#: 0.5 Hz steps (around wheel hop, 8-10 Hz on the default car)
ROAD_HOLDING_DWELL_HZ = np.array([1.0, *np.arange(6.0, 13.01, 0.5)])


@dataclass(frozen=True)
class RoadHoldingDwell:
    """Heave sine dwell figures of one controller: bounce gain at 1 Hz and the wheel-band tyre-load peaks."""

    bounce_1hz_m_per_m: float
    tyre_peak_n_per_m: np.ndarray  # (4,) FL, FR, RL, RR: max over 6-13 Hz


def road_holding_dwell(cal: Calibration, controller: str) -> RoadHoldingDwell:
    """:data:`ROAD_HOLDING_DWELL_HZ` heave dwell of ``controller`` on ``cal``'s car."""
    g = measure_frequency_response(cal, controller, "heave", ROAD_HOLDING_DWELL_HZ).gains
    peaks = np.array([np.max(g[f"dynamic_tyre_force_n_{c}"][1:]) for c in CORNERS])
    return RoadHoldingDwell(float(g["bounce_m"][0]), peaks)
