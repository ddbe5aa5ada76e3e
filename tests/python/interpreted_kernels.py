"""The numba kernels' workload of tests/python/test_interpreted_kernels.py, run compiled or interpreted.

    NUMBA_DISABLE_JIT=1 python tests/python/interpreted_kernels.py OUT.npz [--fixed]

runs :func:`workload` with numba's JIT disabled (every ``@njit`` function is then the plain Python
function: the source as written, executed by CPython and numpy) and saves the arrays; the test runs
the same workload compiled in its own process and compares. Short runs: about 10 s interpreted.
"""

from __future__ import annotations

import sys

import numpy as np

from frac import plant
from frac.calibration import Calibration, load_calibration
from frac.controllers import make_controller
from frac.controllers.frac_law import DIAG_NAMES, MODES, FracController, frac_law_step
from frac.fam import FlcFam, ScheduleFam, clipped_union_centroid
from frac.plant import FullCarPlant, Imperfections, PlantOutputs, _advance, record_outputs, rk4_step, state_derivative
from frac.road import make_road
from frac.simulate import simulate

#: the closed loops run (control periods of 1 ms): passive, the float law (exact and dense), FLC, PID
CONTROLLERS = ("passive", "frac", "frac-dense", "frac-const-gains", "flc", "pid")
DURATION_S = 0.12
#: two cars: the nominal one, and one with Coulomb friction, a payload off centre and a weak damper
CARS = (
    Imperfections(),
    Imperfections(coulomb_friction_n=(60.0, 60.0, 40.0, 40.0), friction_regularising_speed_m_per_s=0.05,
                  payload_kg=120.0, payload_forward_m=-0.6, damper_scale=(0.5, 1.0, 1.0, 1.0)),
)  # fmt: skip
#: the law's own kernel, stepped directly: periods, and a tight projection bound so it is reached
LAW_STEPS = 120
LAW_RHO_MAX = 2.0
#: the fuzzy sets' inputs: through zero, both saturations and every set boundary of Table 1's range
GRID = np.linspace(-1.3, 1.3, 261)


def workload(fixed: bool = False) -> dict[str, np.ndarray]:
    """Every recorded signal of each closed loop, and the fuzzy gains over :data:`GRID`, by name."""
    cal = load_calibration()
    road = make_road("iso8608", cal.vehicle, road_class="D", seed=3)
    out: dict[str, np.ndarray] = {}
    for name in (*CONTROLLERS, *(("frac-fixed",) if fixed else ())):
        run = simulate(cal, name, road, DURATION_S, imperfections=list(CARS))
        out[f"loop/{name}"] = np.array([str(run.settings["loop"])])
        for sig, arr in run.signals.items():
            out[f"{name}/{sig}"] = np.asarray(arr)
    sched = ScheduleFam.from_calibration(cal.frac.schedule)
    kp, kd = sched.gains_many(GRID)
    out["fam/kp"], out["fam/kd"] = kp, kd
    out["fam/dense"] = np.stack(sched.dense_tables(256))
    flc = FlcFam.from_calibration(cal.flc)
    out["flc/force"] = np.array([[flc.force(e, de) for de in GRID[::13]] for e in GRID[::13]])
    tris = np.array([[-1.0, -0.5, 0.0], [-0.5, 0.0, 0.5], [0.0, 0.5, 1.0]])
    out["centroid"] = np.array([clipped_union_centroid(tris, np.array([a, 1.0 - a, a * a])) for a in GRID[130::5]])
    return out | _law_kernel(cal) | _plant_kernels(cal)


def _law_kernel(cal: Calibration) -> dict[str, np.ndarray]:
    """``frac_law_step`` in every mode (exact and dense FAM) on deflections growing to beyond the travel.

    ``law/<controller>/<mode>``: (step, car, corner, [diagnostics..., force, rho_hat]).
    """
    out: dict[str, np.ndarray] = {}
    amp = np.geomspace(1e-4, 0.3, LAW_STEPS)
    phase0 = np.arange(8.0).reshape(2, 4)
    for name in ("frac", "frac-dense"):
        ctrl = make_controller(name, cal, 2)
        assert isinstance(ctrl, FracController)
        params = ctrl.params._replace(rho_hat_max=LAW_RHO_MAX)
        for mode, code in MODES.items() if name == "frac" else [("fuzzy", MODES["fuzzy"])]:
            q, r, b, rho_hat, sigma_int = (np.zeros((2, 4)) for _ in range(5))
            force, diag = np.zeros((2, 4)), np.zeros((2, 4, len(DIAG_NAMES)))
            rec = np.empty((LAW_STEPS, 2, 4, len(DIAG_NAMES) + 2))
            for k in range(LAW_STEPS):
                phase = 2.0 * np.pi * 7.0 * k * params.period_s + phase0
                d = amp[k] * np.sin(phase)
                dd = amp[k] * 44.0 * np.cos(phase)
                frac_law_step(params, code, d, dd, 0.5 * dd, q, r, b, rho_hat, sigma_int, force, diag)
                rec[k, ..., :-2], rec[k, ..., -2], rec[k, ..., -1] = diag, force, rho_hat
            out[f"law/{name}/{mode}"] = rec
    return out


def _plant_kernels(cal: Calibration) -> dict[str, np.ndarray]:
    """The plant's Python-facing kernels on a random state: derivative, one RK4 step, one period, outputs."""
    params = FullCarPlant(cal, list(CARS)).params
    rng = np.random.default_rng(7)
    state = rng.normal(scale=0.01, size=(2, 14))
    z = rng.normal(scale=0.01, size=(3, 2, 4))
    u = rng.normal(scale=800.0, size=(2, 4))
    h = cal.timing.control_period_s
    out = {"plant/derivative": state_derivative(state, z[0], u, params)}
    stepped = state.copy()
    rk4_step(stepped, z[0], z[1], z[2], u, h, params)
    advanced = state.copy()
    codes = [_advance(advanced, z, u, h, 1, params), _advance(state.copy(), z, u * np.nan, h, 1, params),
             _advance(state.copy(), z * np.inf, u, h, 1, params)]  # fmt: skip
    out |= {"plant/rk4_step": stepped, "plant/advance": advanced, "plant/advance_codes": np.array(codes)}
    rec = PlantOutputs.empty(2)
    record_outputs(state, z[0], u, params, rec)
    return out | {f"plant/{name}": np.asarray(getattr(rec, name)) for name in PlantOutputs._fields}


def main(argv: list[str]) -> int:
    compiled = np.array([hasattr(plant.rk4_step, "py_func")])  # a numba dispatcher, not the plain function
    np.savez(argv[0], **workload(fixed="--fixed" in argv[1:]), **{"jit/compiled": compiled})
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
