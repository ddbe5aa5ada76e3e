"""The fuzzy robust-adaptive law (paper eqs. 3–15, 36, Table 1): the float reference.

This module is the executable form of docs/control-law.md section 3 and the reference the
fixed-point C library (firmware/src/frac_law.c) is held against. Each corner is controlled
independently from its own deflection, deflection rate and upper-end velocity.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from frac import current_name
from frac.calibration import Calibration
from frac.controllers.base import Controller, ControllerError
from frac.controllers.reference import filter_coefficient, split_coefficient, tracking_errors
from frac.corners import N_CORNERS
from frac.fam import ScheduleFam, dense_lookup, new_scratch, schedule_eval, schedule_input

#: The law's modes, by name: the one Python home of the raw values (FRAC_MODE_* of frac_law.h, checked at
#: load of the C library; the DBC's Mode / ModeRequest value table, checked by tests/python/test_dbc.py).
MODE_PASSIVE = 0
MODE_CONSTANT_GAINS = 1
MODE_FUZZY = 2
MODES = {"passive": MODE_PASSIVE, "constant-gains": MODE_CONSTANT_GAINS, "fuzzy": MODE_FUZZY}
#: old mode names, accepted for one release with a FracDeprecationWarning
DEPRECATED_MODES = {"fixed": "constant-gains"}


def resolve_mode(mode: str) -> str:
    """The mode name ``mode`` stands for (a deprecated name gives a warning); unknown names raise ControllerError."""
    mode = current_name(mode, DEPRECATED_MODES, "FRAC mode")
    if mode not in MODES:
        raise ControllerError(f"unknown FRAC mode {mode!r}; choose one of {', '.join(MODES)}")
    return mode


class FracLawParams(NamedTuple):
    """Everything the kernel needs, as plain numbers and arrays (numba-friendly)."""

    period_s: float
    tau_s: float
    beta: float
    beta_c: float  # damping-split low-pass, 1 - exp(-2 pi f_c T); 0 = no split
    eps_d: float
    eps_p: float
    alpha1: float
    gamma: float
    psi: float
    B1: float
    rho_hat_initial: float
    rho_hat_max: float
    rho_leak_per_s: float
    sigma_integral_max_m: float
    force_limit_n: float
    constant_kd: float
    constant_lambda: float
    K0: np.ndarray  # (4,) N/m
    C0: np.ndarray  # (4,) N s/m, on the body band b = LPF_fc(delta_dot)
    C0_hi: np.ndarray  # (4,) N s/m, on delta_dot - b
    M0: np.ndarray  # (4,) kg
    sf1: float
    sf2_lambda: float
    sf2_kd: float
    input_sets: np.ndarray
    lambda_sets: np.ndarray
    kd_sets: np.ndarray
    rule_lambda: np.ndarray
    rule_kd: np.ndarray
    use_dense_fam: bool
    dense_lambda: np.ndarray  # raw λ centroid at equally spaced z (only with use_dense_fam)
    dense_kd: np.ndarray

    @classmethod
    def from_calibration(cls, cal: Calibration, fam: str = "exact") -> FracLawParams:
        if fam not in FAM_EVALUATIONS:
            raise ControllerError(f"unknown FAM evaluation {fam!r}; choose one of {', '.join(FAM_EVALUATIONS)}")
        g = cal.frac
        sched = ScheduleFam.from_calibration(g.schedule)
        dense = fam == "dense"
        dense_l, dense_k = _dense_tables(sched) if dense else (np.zeros(2), np.zeros(2))
        T = cal.timing.control_period_s
        return cls(
            period_s=T,
            tau_s=g.reference_time_constant_s,
            beta=filter_coefficient(T, g.reference_time_constant_s),
            beta_c=split_coefficient(T, g.damping_split_hz),
            eps_d=g.eps_d,
            eps_p=g.eps_p,
            alpha1=g.alpha1,
            gamma=g.gamma,
            psi=g.psi,
            B1=g.B1,
            rho_hat_initial=g.rho_hat_initial,
            rho_hat_max=g.rho_hat_max,
            rho_leak_per_s=g.rho_hat_leakage_per_s,
            sigma_integral_max_m=g.sigma_integral_max_m,
            force_limit_n=cal.actuator.force_limit_n,
            constant_kd=g.constant_kd_n_s_per_m,
            constant_lambda=g.constant_lambda_per_s,
            K0=np.array(g.nominal_stiffness_n_per_m),
            C0=np.array(g.nominal_damping_n_s_per_m),
            C0_hi=np.array(g.nominal_damping_above_split_n_s_per_m),
            M0=np.array(g.nominal_mass_kg),
            sf1=sched.sf1_per_s,
            sf2_lambda=sched.sf2_lambda,
            sf2_kd=sched.sf2_kd,
            input_sets=sched.input_sets,
            lambda_sets=sched.lambda_sets,
            kd_sets=sched.kd_sets,
            rule_lambda=sched.rule_lambda,
            rule_kd=sched.rule_kd,
            use_dense_fam=dense,
            dense_lambda=dense_l,
            dense_kd=dense_k,
        )


FAM_EVALUATIONS = ("exact", "dense")
_DENSE_CACHE: dict[tuple[object, ...], tuple[np.ndarray, np.ndarray]] = {}


def _dense_tables(sched: ScheduleFam) -> tuple[np.ndarray, np.ndarray]:
    key = (sched.input_sets.tobytes(), sched.lambda_sets.tobytes(), sched.kd_sets.tobytes(),
           sched.rule_lambda.tobytes(), sched.rule_kd.tobytes())  # fmt: skip
    if key not in _DENSE_CACHE:
        _DENSE_CACHE[key] = sched.dense_tables()
    return _DENSE_CACHE[key]


@njit(cache=True, inline="always")
def _sat(s: float) -> float:
    if s > 1.0:
        return 1.0
    if s < -1.0:
        return -1.0
    return s


@njit(cache=True)
def frac_law_step(
    p: FracLawParams,
    mode: int,
    delta: np.ndarray,
    delta_dot: np.ndarray,
    v: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    b: np.ndarray,
    rho_hat: np.ndarray,
    sigma_int: np.ndarray,
    force: np.ndarray,
    diag: np.ndarray,
) -> None:
    """One period for every corner of every car (arrays ``(n, 4)``); states updated in place.

    ``diag[k, i, :]`` receives the signals named in :data:`DIAG_NAMES`, in that order.
    """
    hl = np.zeros(p.lambda_sets.shape[0])
    hk = np.zeros(p.kd_sets.shape[0])
    scratch_l = new_scratch(p.lambda_sets.shape[0])
    scratch_k = new_scratch(p.kd_sets.shape[0])
    n_cars = delta.shape[0]
    for k in range(n_cars):
        for i in range(delta.shape[1]):
            d = delta[k, i]
            dd = delta_dot[k, i]
            vi = v[k, i]
            x_t, x_t_dot, xd_ddot = tracking_errors(d, dd, vi, q[k, i], r[k, i], p.tau_s)
            z = schedule_input(x_t, x_t_dot, p.sf1)
            if mode == MODE_FUZZY and p.use_dense_fam:
                lam = p.sf2_lambda * dense_lookup(z, p.dense_lambda)
                kd = p.sf2_kd * dense_lookup(z, p.dense_kd)
            elif mode == MODE_FUZZY:
                lam_raw, kd_raw = schedule_eval(
                    z, p.input_sets, p.lambda_sets, p.kd_sets, p.rule_lambda, p.rule_kd, hl, hk, scratch_l, scratch_k
                )
                lam = p.sf2_lambda * lam_raw
                kd = p.sf2_kd * kd_raw
            else:
                lam = p.constant_lambda
                kd = p.constant_kd
            sigma = x_t_dot + lam * x_t
            xr_ddot = xd_ddot + lam * x_t_dot
            n_yr = np.sqrt(d * d + dd * dd + xr_ddot * xr_ddot)
            w = n_yr * abs(sigma)
            rho = rho_hat[k, i]
            b_i = b[k, i]
            u_nominal = p.K0[i] * d + p.C0[i] * b_i + p.C0_hi[i] * (dd - b_i) + p.M0[i] * xr_ddot
            u_p = rho * n_yr * _sat(n_yr * sigma / p.eps_p)
            e_s = np.exp(-p.gamma * sigma_int[k, i])
            rho_d = p.B1 * abs(sigma) + (p.psi * p.psi / p.gamma) * (e_s - e_s * e_s)
            u_d = rho_d * _sat(sigma / p.eps_d)
            u = u_nominal + u_p + u_d + kd * sigma
            if mode == MODE_PASSIVE:
                out = 0.0
            elif u > p.force_limit_n:
                out = p.force_limit_n
            elif u < -p.force_limit_n:
                out = -p.force_limit_n
            else:
                out = u
            force[k, i] = out
            diag[k, i, 0] = sigma
            diag[k, i, 1] = lam
            diag[k, i, 2] = kd
            diag[k, i, 3] = rho_d
            diag[k, i, 4] = u
            diag[k, i, 5] = z
            diag[k, i, 6] = x_t
            diag[k, i, 7] = x_t_dot
            diag[k, i, 8] = xr_ddot
            # state updates, after the output (docs/control-law.md section 3)
            if mode != MODE_PASSIVE:
                if w > p.eps_p:
                    rho += p.period_s * p.alpha1 * w
                rho -= p.period_s * p.rho_leak_per_s * rho
                if rho > p.rho_hat_max:
                    rho = p.rho_hat_max
                rho_hat[k, i] = rho
                s_new = sigma_int[k, i] + p.period_s * abs(sigma)
                sigma_int[k, i] = s_new if s_new < p.sigma_integral_max_m else p.sigma_integral_max_m
            q[k, i] += p.beta * (vi - q[k, i])
            r[k, i] += p.beta * (d - r[k, i])
            b[k, i] = b_i + p.beta_c * (dd - b_i)


DIAG_NAMES = (
    "sigma_m_s",
    "lambda_per_s",
    "kd_n_s_per_m",
    "rho_d_n",
    "force_unsat_n",
    "schedule_input",
    "x_tilde_m",
    "x_tilde_dot_m_s",
    "xr_ddot_m_s2",
)


class FracController(Controller):
    """Float reference of the fuzzy robust-adaptive controller.

    ``mode``: ``"fuzzy"`` (Table 1 scheduling, default), ``"constant-gains"`` (the calibration's
    constant λ and K_D) or ``"passive"`` (0 N; filters keep running so a later switch is bumpless).
    ``fam``: ``"exact"`` (the reference: exact Mamdani centroid every step) or ``"dense"``
    (interpolation in 16 385 exact samples, < 1e-6 of the output span away; for large batches).
    """

    name = "frac"

    def __init__(self, cal: Calibration, n_cars: int = 1, mode: str = "fuzzy", fam: str = "exact") -> None:
        super().__init__(n_cars)
        self.params = FracLawParams.from_calibration(cal, fam)
        self.set_mode(mode)
        shape = (self.n_cars, N_CORNERS)
        self.q = np.zeros(shape)
        self.r = np.zeros(shape)
        self.b = np.zeros(shape)  # body-band deflection rate (damping split)
        self.rho_hat = np.full(shape, self.params.rho_hat_initial)
        self.sigma_integral = np.zeros(shape)
        self._force = np.zeros(shape)
        self._diag = np.zeros((*shape, len(DIAG_NAMES)))

    def set_mode(self, mode: str) -> None:
        mode = resolve_mode(mode)
        self.mode = mode
        self._mode_code = MODES[mode]

    def reset_adaptation(self) -> None:
        """Tester command "reset adaptation": ρ̂ back to ρ̂(0), ∫|σ|dt to 0; filters kept."""
        self.rho_hat[:] = self.params.rho_hat_initial
        self.sigma_integral[:] = 0.0

    def reset(self) -> None:
        self.q[:] = 0.0
        self.r[:] = 0.0
        self.b[:] = 0.0
        self.reset_adaptation()

    def step(
        self, deflection_m: np.ndarray, deflection_rate_m_s: np.ndarray, upper_velocity_m_s: np.ndarray
    ) -> np.ndarray:
        self._check_shape(deflection_m, deflection_rate_m_s, upper_velocity_m_s)
        frac_law_step(
            self.params,
            self._mode_code,
            deflection_m,
            deflection_rate_m_s,
            upper_velocity_m_s,
            self.q,
            self.r,
            self.b,
            self.rho_hat,
            self.sigma_integral,
            self._force,
            self._diag,
        )
        return self._force.copy()

    def diagnostics(self) -> dict[str, np.ndarray]:
        out = {name: self._diag[:, :, j].copy() for j, name in enumerate(DIAG_NAMES)}
        out["rho_hat"] = self.rho_hat.copy()
        return out
