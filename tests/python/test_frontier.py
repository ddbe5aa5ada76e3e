"""The LQR frontier: textbook quarter-car results, exact evaluation, agreement with the time domain, budgets.

Validation of docs/frontier.md §6: (i) on a quarter car with white road velocity the passive RMS
figures equal the closed-form Lyapunov results, the LQR is optimal for its cost (cross term
included), the Hedrick–Butsuen invariant points hold for every design and the trade-off is
monotone; (ii) for the passive full car the frequency-domain figures agree with `frac simulate`
(3 seeds × 60 s pooled) within 3 %, and an LQR closed loop agrees with its own time-domain
simulation on the generated roads; (iii) the frontier at passive's budget is feasible, stable and
better than passive.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import linalg, signal

from frac.calibration import Calibration
from frac.cli import main
from frac.corners import CORNERS
from frac.frontier.budget import Budget, BudgetError, Frontier, distance_to_frontier
from frac.frontier.lqr import CostWeights, Gain, closed_loop, closed_loop_figures, closed_loop_variances, lqr_gain
from frac.frontier.measure import STANDARD_CASES, RoadCase, measure_passive
from frac.frontier.model import CarModel, full_car, quarter_car
from frac.frontier.spectra import RoadSpectrum, SpectralGrid, integrate_psd
from frac.iso2631 import WK, apply_weighting, weighting_response
from frac.road import Iso8608Road, make_road

# the calibration's FL corner as a quarter car: sprung share 290.9 kg (Appendix C)
MS, MU, K, C, KT = 1000.0 * (1.2 / 2.2) * (0.8 / 1.5), 60.0, 16000.0, 1200.0, 150000.0
#: one-sided white road-velocity PSD of ISO C at 20 m/s, (m/s)²/Hz: (2π)² Gd(n0) n0² v
G_W = (2 * math.pi) ** 2 * 256e-6 * 0.1**2 * 20.0


def _white_velocity_grid(spectrum: RoadSpectrum, wheels: int, road_pole_rad_s: float = 0.0) -> SpectralGrid:
    """Independent wheels with white road velocity through ż = −ω₀ z + w: G_z = G_W / (ω² + ω₀²), 0.1 mHz–1 MHz."""
    f = np.exp(np.linspace(math.log(1e-4), math.log(1e6), 6001))
    g = G_W / ((2 * math.pi * f) ** 2 + road_pole_rad_s**2)
    s = g[:, None, None] * np.eye(wheels)[None]
    return SpectralGrid(spectrum, f, s.astype(np.complex128), weighting_response(f), wheels)


@pytest.fixture(scope="module")
def qcar() -> CarModel:
    return quarter_car(MS, MU, K, C, KT)


@pytest.fixture(scope="module")
def spectrum_c20(calibration: Calibration) -> RoadSpectrum:
    return RoadSpectrum.for_vehicle(calibration.vehicle, "C", 20.0)


@pytest.fixture(scope="module")
def white_q(spectrum_c20: RoadSpectrum) -> SpectralGrid:
    return _white_velocity_grid(spectrum_c20, 1)


# --- (i) quarter car, white road velocity ------------------------------------------------------------


def test_passive_quarter_car_rms_equals_closed_form_for_white_road_velocity(qcar: CarModel, white_q: SpectralGrid):
    """Lyapunov solution in closed form (W = G_W / 2 the two-sided intensity of ż; cf. Gobbi & Mastinu 2001)."""
    w = G_W / 2.0
    acc = w * (C**2 * KT + K**2 * (MS + MU)) / (2 * C * MS**2)
    travel = w * (MS + MU) / (2 * C)
    m = MS + MU
    tyre = w * (C**2 * KT * m**2 + K**2 * m**3 - 2 * K * KT * MS * MU * m + KT**2 * MS**2 * MU) / (2 * C * MS**2)
    var = closed_loop_variances(qcar, Gain.passive(qcar), white_q)[1:]  # drop the Wk row
    got = {"acc": var[qcar.rows("heave")][0], "travel": var[qcar.rows("travel")][0], "tyre": var[qcar.rows("tyre")][0]}
    for name, expected in (("acc", acc), ("travel", travel), ("tyre", tyre)):
        assert got[name] == pytest.approx(expected, rel=1e-4), name  # measured: 1e-14, 1e-14, 2e-6


def _cost(model: CarModel, gain: Gain, weights: CostWeights, grid: SpectralGrid) -> float:
    var = closed_loop_variances(model, gain, grid)[1:]
    heave = var[model.rows("heave")][0]
    corners = weights.travel @ var[model.rows("travel")] + weights.tyre @ var[model.rows("tyre")]
    return float(weights.heave * heave + corners + weights.control * np.sum(var[model.rows("force")]))


def test_quarter_car_lqr_is_optimal_for_its_cost_including_the_cross_term(
    qcar: CarModel, spectrum_c20: RoadSpectrum, white_q: SpectralGrid
):
    """Any perturbation of the gain (keeping the static follow, so the variances stay finite) costs more."""
    frontier = Frontier(None, spectrum_c20, model=qcar, grid=white_q, road_pole_rad_s=0.0)
    weights = frontier.weights(np.array([-1.0, 0.5]), "unweighted")
    gain = lqr_gain(qcar, weights, 0.0)
    best = _cost(qcar, gain, weights, white_q)
    xs = qcar.static_road_response()
    rng = np.random.default_rng(0)
    for _ in range(12):
        k_x = gain.k_x * (1.0 + 0.05 * rng.standard_normal(gain.k_x.shape))
        worse = _cost(qcar, Gain(k_x, -k_x @ xs, gain.k_w, "unweighted"), weights, white_q)
        assert worse > best * (1 + 1e-6), f"perturbed gain cost {worse:.6g} <= LQR {best:.6g}"
    # and the optimum equals the Riccati value W tr(Gᵀ P G) of the design model in relative coordinates
    a, b = qcar.a, qcar.b_u
    cost_rows = np.concatenate([np.arange(4)[qcar.rows(g)] for g in ("heave", "travel", "tyre")])
    cc, dd = qcar.c[cost_rows], qcar.d_u[cost_rows]
    wv = np.concatenate([[weights.heave], weights.travel, weights.tyre])
    p = linalg.solve_continuous_are(a, b, cc.T @ (wv[:, None] * cc), dd.T @ (wv[:, None] * dd) + weights.control,
                                    s=cc.T @ (wv[:, None] * dd))  # fmt: skip
    noise = -xs  # ξ = x − X_s z: the road velocity enters as −X_s w
    assert best == pytest.approx(G_W / 2 * (noise.T @ p @ noise).item(), rel=1e-4)  # measured 3e-6


@pytest.mark.parametrize("theta", [(-3.0, -3.0), (0.0, 0.0), (2.0, -1.0), (-1.0, 3.0)])
def test_hedrick_butsuen_invariant_points_hold_for_every_design(qcar: CarModel, theta: tuple[float, float]):
    """Body acceleration per road height is k_t/m_s at √(k_t/m_u); travel is (m_s+m_u)/m_s at √(k_t/(m_s+m_u))."""
    spectrum = RoadSpectrum("C", 20.0, 2.2, 1.5)
    grid = SpectralGrid.build(spectrum, wheels=1)
    frontier = Frontier(None, spectrum, model=qcar, grid=grid, road_pole_rad_s=0.0)
    gain = frontier.gain(np.array(theta), "unweighted")
    f1, f2 = math.sqrt(KT / MU) / (2 * math.pi), math.sqrt(KT / (MS + MU)) / (2 * math.pi)
    a, b, c, d = closed_loop(qcar, gain)
    h = {f: c @ np.linalg.solve(2j * math.pi * f * np.eye(a.shape[0]) - a, b) + d for f in (f1, f2)}
    assert abs(h[f1][qcar.rows("heave")][0, 0]) == pytest.approx(KT / MS, rel=1e-9)
    assert abs(h[f2][qcar.rows("travel")][0, 0]) == pytest.approx((MS + MU) / MS, rel=1e-9)


def test_quarter_car_trade_off_is_monotone_and_beats_passive(qcar: CarModel, spectrum_c20: RoadSpectrum):
    """A heavier travel weight always buys less travel for more acceleration (the textbook LQR curve)."""
    grid = SpectralGrid.build(spectrum_c20, wheels=1)
    frontier = Frontier(None, spectrum_c20, model=qcar, grid=grid, road_pole_rad_s=0.0)
    figs = [frontier.figures(np.array([t, 0.0]), "unweighted") for t in np.linspace(-4.0, 4.0, 17)]
    travel = np.array([f.travel_rms_m[0] for f in figs])
    acc = np.array([f.heave_acc_rms_m_s2 for f in figs])
    assert np.all(np.diff(travel) < 0.0) and np.all(np.diff(acc) > 0.0)
    point = frontier.best_at(frontier.passive_budget)
    assert point.feasible and 8.0 < frontier.gain_pp(point) < 20.0  # 12.7 % measured (docs/frontier.md)


# --- the full car: spectra and evaluation --------------------------------------------------------------


def test_road_matrix_is_hermitian_with_the_rear_delay_and_the_band_variance(
    calibration: Calibration, spectrum_c20: RoadSpectrum
):
    grid = SpectralGrid.build(spectrum_c20)
    s = grid.s
    assert np.allclose(s, np.conj(np.swapaxes(s, 1, 2)), rtol=0, atol=1e-18)
    assert np.min(np.linalg.eigvalsh(s[1:-1])) > -1e-18  # positive semi-definite
    tau = (calibration.vehicle.cg_to_front_axle_m + calibration.vehicle.cg_to_rear_axle_m) / 20.0
    f = grid.f_hz
    assert np.allclose(s[:, 2, 0], s[:, 0, 0] * np.exp(-2j * np.pi * f * tau))  # S_RF = G e^{-jωτ}
    road = make_road("iso8608", calibration.vehicle, road_class="C")
    assert isinstance(road, Iso8608Road)
    assert float(integrate_psd(f, s[:, 0, 0].real)) == pytest.approx(road.profile_variance_m2, rel=2e-3)


def test_full_car_lqr_evaluation_equals_lyapunov_on_its_design_road(calibration: Calibration, spectrum_c20):
    """Closed loop + leaky white roads (no delay): frequency-domain variances = Lyapunov equation."""
    model = full_car(calibration)
    pole = 2 * math.pi * spectrum_c20.band_hz[0]
    frontier = Frontier(calibration, spectrum_c20)
    for heave_cost in ("unweighted", "wk"):
        gain = frontier.gain(np.zeros(10), heave_cost)
        a, b, c, d = closed_loop(model, gain)
        n, k = a.shape[0], 4
        big_a = np.block([[a, b], [np.zeros((k, n)), -pole * np.eye(k)]])
        big_g = np.vstack([np.zeros((n, k)), np.eye(k)])
        x = linalg.solve_continuous_lyapunov(big_a, -(G_W / 2) * big_g @ big_g.T)
        big_c = np.hstack([c, d])
        lyap = np.diag(big_c @ x @ big_c.T)
        freq = closed_loop_variances(model, gain, _white_velocity_grid(spectrum_c20, 4, pole))[1:]
        assert np.max(np.abs(freq / lyap - 1.0)) < 1e-3, heave_cost  # measured 2e-4 (band ends at 0.1 mHz, 1 MHz)


def test_frequency_grid_is_fine_enough(calibration: Calibration):
    """Halving the frequency step changes no RMS figure by more than 1e-4 (passive and LQR, both roads)."""
    for case in STANDARD_CASES:
        frontier = Frontier(calibration, RoadSpectrum.for_vehicle(calibration.vehicle, case.road_class,
                                                                 case.speed_m_per_s))  # fmt: skip
        for heave_cost in ("unweighted", "wk"):
            assert frontier.grid_error(np.zeros(10), heave_cost) < 1e-4
            assert frontier.grid_error(np.full(10, -3.0), heave_cost) < 1e-4


# --- (ii) frequency domain against the time domain ------------------------------------------------------


@pytest.mark.parametrize("case", STANDARD_CASES, ids=lambda c: c.key)
def test_passive_full_car_frequency_domain_matches_simulation_within_3_percent(
    calibration: Calibration, case: RoadCase
):
    """`frac simulate`, 3 seeds × 60 s pooled, against the exact integral (measured: within 1.4 % / 2.4 %)."""
    frontier = Frontier(calibration, RoadSpectrum.for_vehicle(calibration.vehicle, case.road_class,
                                                             case.speed_m_per_s))  # fmt: skip
    measured = measure_passive(calibration, case)
    p = frontier.passive
    pairs = {
        "heave": (measured.heave_acc_rms_m_s2, p.heave_acc_rms_m_s2),
        "heave Wk": (measured.heave_acc_wk_rms_m_s2, p.heave_acc_wk_rms_m_s2),
        **{f"travel {c}": (measured.travel_rms_m[i], p.travel_rms_m[i]) for i, c in enumerate(CORNERS)},
        **{f"tyre {c}": (measured.tyre_load_rms_ratio[i], p.tyre_load_rms_ratio[i])
           for i, c in enumerate(CORNERS)},
        "pitch": (measured.attitude_acc_rms_rad_s2[0], p.attitude_acc_rms_rad_s2[0]),
        "roll": (measured.attitude_acc_rms_rad_s2[1], p.attitude_acc_rms_rad_s2[1]),
    }  # fmt: skip
    errors = {k: t / f - 1.0 for k, (t, f) in pairs.items()}
    worst = max(errors, key=lambda k: abs(errors[k]))
    print(f"\n{case.label}: worst {worst} {errors[worst]:+.2%}")
    for name, err in errors.items():
        assert abs(err) <= 0.03, f"{name}: simulation / frequency domain − 1 = {err:+.2%}"


def test_lqr_closed_loop_matches_its_time_domain_simulation_on_the_generated_roads(calibration: Calibration):
    """The frontier design at passive's budget (Wk cost), simulated linearly on seeds 0–2 × 60 s: within 3 %."""
    case = STANDARD_CASES[0]
    spectrum = RoadSpectrum.for_vehicle(calibration.vehicle, case.road_class, case.speed_m_per_s)
    frontier = Frontier(calibration, spectrum)
    gain = frontier.gain(np.array([-1.2, -1.1, -2.0, -2.1, -1.7, -1.7, -1.2, -1.1, -1.2, -1.9]), "wk")
    expected = closed_loop_figures(frontier.model, gain, frontier.grid)
    a, b, c, d = closed_loop(frontier.model, gain)
    dt = 1e-3
    t = np.arange(0.0, 60.0, dt)
    sq = []
    for seed in (0, 1, 2):
        z = make_road("iso8608", calibration.vehicle, road_class="C", seed=seed).heights(t)
        _, y, _ = signal.lsim((a, b, c, d), z, t)
        wk = apply_weighting(y[:, 0], 1.0 / dt, WK)
        sq.append(np.concatenate([[np.mean(wk**2)], np.mean(y**2, axis=0)]))
    rms = np.sqrt(np.mean(sq, axis=0))
    m = frontier.model
    out = rms[1:]  # the model's outputs, after the Wk heave
    got = {"heave": out[0], "heave Wk": rms[0], **{f"travel {i}": out[m.rows("travel")][i] for i in range(4)},
           **{f"tyre {i}": out[m.rows("tyre")][i] for i in range(4)},
           **{f"force {i}": out[m.rows("force")][i] for i in range(4)}}  # fmt: skip
    want = {"heave": expected.heave_acc_rms_m_s2, "heave Wk": expected.heave_acc_wk_rms_m_s2,
            **{f"travel {i}": expected.travel_rms_m[i] for i in range(4)},
            **{f"tyre {i}": expected.tyre_load_rms_n[i] for i in range(4)},
            **{f"force {i}": expected.force_rms_n[i] for i in range(4)}}  # fmt: skip
    errors = {name: got[name] / want[name] - 1.0 for name in want}
    print("\nLQR closed loop, time / frequency domain − 1:", {k: f"{v:+.2%}" for k, v in errors.items()})
    for name, err in errors.items():
        assert abs(err) <= 0.03, f"{name}: {err:+.2%}"


# --- (iii) the frontier at passive's budget ---------------------------------------------------------------


@pytest.fixture(scope="module")
def frontiers(calibration: Calibration) -> dict[str, Frontier]:
    vehicle = calibration.vehicle
    return {c.key: Frontier(calibration, RoadSpectrum.for_vehicle(vehicle, c.road_class, c.speed_m_per_s))
            for c in STANDARD_CASES}  # fmt: skip


@pytest.mark.parametrize("heave_cost", ["unweighted", "wk"])
@pytest.mark.parametrize("key", ["C20", "D10"])
def test_frontier_at_passive_budget_is_feasible_stable_and_better_than_passive(
    frontiers: dict[str, Frontier], key: str, heave_cost: str
):
    frontier = frontiers[key]
    point = frontier.best_at(frontier.passive_budget, heave_cost)
    f, p = point.figures, frontier.passive
    assert point.feasible
    assert f.max_real_pole_per_s < 0.0  # the LQR closed loop is stable
    assert np.all(f.travel_rms_m <= p.travel_rms_m * 1.001)
    assert np.all(f.tyre_load_rms_ratio <= p.tyre_load_rms_ratio * 1.001)
    assert np.all(f.attitude_acc_rms_rad_s2 <= p.attitude_acc_rms_rad_s2 * 1.001)
    gain = frontier.gain_pp(point)
    assert gain > 10.0, f"frontier gain at passive's budget {gain:.1f} %"  # measured 22.9–37.2 % (docs/frontier.md)
    assert point.grid_error < 1e-4


def test_more_budget_never_buys_less_comfort(frontiers: dict[str, Frontier]):
    """The full-car frontier is monotone in the budget (measured over the 5 x 3 grid of docs/frontier.md)."""
    frontier = frontiers["C20"]
    gain = {s: frontier.gain_pp(frontier.best_at(frontier.passive_budget.scaled(*s))) for s in
            ((1.0, 1.0), (1.2, 1.0), (1.0, 1.1), (0.85, 1.0))}  # fmt: skip
    assert gain[(0.85, 1.0)] < gain[(1.0, 1.0)] < min(gain[(1.2, 1.0)], gain[(1.0, 1.1)])


def test_distance_of_passive_to_the_frontier_is_the_whole_prize(frontiers: dict[str, Frontier], calibration):
    frontier = frontiers["C20"]
    passive = measure_passive(calibration, STANDARD_CASES[0])
    d = distance_to_frontier(frontier, passive, passive, heave_costs=("unweighted",))
    assert d.controller_gain_pp["unweighted"] == 0.0
    assert np.allclose(d.travel_ratio, 1.0) and np.allclose(d.tyre_ratio, 1.0)
    prize = frontier.gain_pp(frontier.best_at(frontier.passive_budget))
    assert d.distance_pp["unweighted"] == pytest.approx(prize, abs=0.05)


def test_budget_rejects_unusable_limits_in_one_line(frontiers: dict[str, Frontier]):
    with pytest.raises(BudgetError, match="positive finite"):
        Budget(np.array([0.01, -0.01, 0.01, 0.01]), np.full(4, 0.2))
    with pytest.raises(BudgetError, match="one value per corner"):
        Budget(np.full(4, 0.01), np.full(3, 0.2))
    with pytest.raises(BudgetError, match="needs 4 corners"):
        frontiers["C20"].best_at(Budget(np.full(2, 0.01), np.full(2, 0.2)))


# --- the command ----------------------------------------------------------------------------------------------


def _frac(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "frac.cli", *args], capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--road-class", "Z"], "not an ISO 8608 class"),
        (["--road-class", "C,D", "--speed", "20,10,5"], "give one or as many"),
        (["--controller", "skyhook"], "unknown controller 'skyhook'"),
        (["--travel-scales", "1,-1"], "must be finite and > 0"),
        (["--seeds", "0"], "--seeds must be >= 1"),
    ],
)
def test_frontier_command_rejects_bad_input_in_one_line(
    tmp_path: Path, args: list[str], message: str, capsys: pytest.CaptureFixture[str]
):
    rc = main(["frontier", *args, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists(), "a refused command writes nothing"


def test_frontier_command_writes_a_complete_json_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """In this process (``frac.cli.main``, as the ``frac`` entry point calls it), so coverage sees the command."""
    out = tmp_path / "fr"
    rc = main(["frontier", "--road-class", "C", "--speed", "20", "--no-measure", "--travel-scales", "1",
               "--tyre-scales", "1", "--out", str(out)])  # fmt: skip
    res = capsys.readouterr()
    assert rc == 0, res.err
    doc = json.loads((out / "frontier.json").read_text())
    assert doc["complete"] is True and doc["generator"] == "frac frontier"
    road = doc["roads"]["C20"]
    assert road["road"]["rear_delay_s"] == pytest.approx(0.11) and road["road"]["coherence"] == "isotropic"
    for h in ("unweighted", "wk"):
        assert road["at_passive_budget"][h]["feasible"] and road["at_passive_budget"][h]["gain_pp"] > 10.0
        assert road["heave_only_at_passive_budget"][h]["gain_pp"] > road["at_passive_budget"][h]["gain_pp"]
        assert (out / f"frontier_C20_{h}.png").stat().st_size > 20_000
    assert "below passive in RMS heave acceleration" in res.out
    assert "frontier 1/1" in res.err  # progress lines


def test_frontier_help_reads_like_a_manual():
    res = _frac(["frontier", "--help"])
    assert res.returncode == 0
    for text in ("--road-class", "--calibration", "--control-weight", "distance to the frontier", "frontier.json",
                 "docs/frontier.md", "examples:"):  # fmt: skip
        assert text in res.stdout
