/**
 * @file frac_law.c
 * @brief The FRAC law per corner and for the four-corner controller.
 *
 * docs/control-law.md section 3 step by step; every intermediate names its
 * format and its row in docs/fixed-point.md "Signals". Products are exact
 * 32 x 32 -> 64; each result is rounded once (half up) into its format and
 * saturated (FRAC_STATUS_SATURATED) if it leaves it. The force terms are
 * summed in 64 bits with 32 fraction bits and clamped once, at the end.
 */
#include <stddef.h>

#include "frac_law.h"

#define Q30_ONE ((int32_t)FRAC_Q30_ONE)

/* ------------------------------------------------------------------------ */
/* Raw units                                                                 */
/* ------------------------------------------------------------------------ */

frac_corner_input frac_input_from_raw(int16_t deflection_raw, int16_t rate_raw, int16_t velocity_raw)
{
    frac_corner_input in;
    /* |raw * MUL| <= 2^15 * 7.04e8 < 2^45; after the shift |delta| <= 0.16384 * 2^31 < 2^29. */
    in.delta = (int32_t)frac_shr_rnd_i64_fast(frac_mul_wide_fast(deflection_raw, FRAC_RAW_DEFLECTION_MUL),
                                  FRAC_RAW_DEFLECTION_SHIFT); /* delta, Q1.31 m */
    /* |rate| <= 3.2768 * 2^27 < 2^29. */
    in.delta_dot = (int32_t)frac_shr_rnd_i64_fast(frac_mul_wide_fast(rate_raw, FRAC_RAW_RATE_MUL), FRAC_RAW_RATE_SHIFT); /* Q5.27 m/s */
    in.velocity = (int32_t)frac_shr_rnd_i64_fast(frac_mul_wide_fast(velocity_raw, FRAC_RAW_RATE_MUL), FRAC_RAW_RATE_SHIFT); /* Q5.27 m/s */
    return in;
}

int16_t frac_force_to_raw(int32_t force_q16)
{
    /* Q16.16 -> integer N, round half up; |result| <= 32768 before the clamp. */
    const int32_t n = frac_clamp(frac_shr_rnd(force_q16, FRAC_F_N), -FRAC_FORCE_RAW_MAX, FRAC_FORCE_RAW_MAX);
    return (int16_t)n;
}

/* ------------------------------------------------------------------------ */
/* Parameters                                                                */
/* ------------------------------------------------------------------------ */

frac_status_t frac_params_check(const frac_params *p)
{
    uint32_t i;
    const int32_t f_max_q16 = FRAC_FORCE_RAW_MAX * 65536;

    if ((p == NULL) || (p->version != FRAC_PARAMS_VERSION) || (p->fam_lambda == NULL) || (p->fam_kd == NULL)) {
        return FRAC_LAW_STATUS_BAD_PARAMS;
    }
    if ((p->beta <= 0) || (p->beta_c < 0) || (p->tau <= 0) || (p->inv_tau <= 0) || (p->sf1 <= 0) || (p->eps_d <= 0) ||
        (p->inv_eps_d <= 0) || (p->inv_eps_p <= 0) || (p->period <= 0) || (p->t_alpha1 < 0) ||
        (p->t_leak < 0) || (p->gamma <= 0) || (p->psi2_over_gamma < 0) || (p->b1 < 0) ||
        (p->rho_hat_initial < 0) || (p->rho_hat_max < p->rho_hat_initial) || (p->s_max <= 0) ||
        (p->constant_lambda < 0) || (p->constant_kd < 0)) {
        return FRAC_LAW_STATUS_BAD_PARAMS;
    }
    /* F_max: whole newtons in (0, FRAC_FORCE_RAW_MAX] so the integer frame never exceeds it. */
    if ((p->force_limit <= 0) || (p->force_limit > f_max_q16) || ((p->force_limit & 0xFFFF) != 0)) {
        return FRAC_LAW_STATUS_BAD_PARAMS;
    }
    /* eps_p in (0, 1): the in-layer n*sigma then fits Q2.30. */
    if ((p->eps_p <= 0) || (p->eps_p >= ((int64_t)1 << FRAC_F_M))) {
        return FRAC_LAW_STATUS_BAD_PARAMS;
    }
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        if ((p->k0[i] < 0) || (p->c0[i] < 0) || (p->c0_hi[i] < 0) || (p->m0[i] <= 0)) {
            return FRAC_LAW_STATUS_BAD_PARAMS;
        }
    }
    return FRAC_STATUS_OK;
}

/* ------------------------------------------------------------------------ */
/* One corner                                                                */
/* ------------------------------------------------------------------------ */

static void corner_clear_diagnostics(frac_corner *corner)
{
    corner->sigma = 0;
    corner->lambda = 0;
    corner->kd = 0;
    corner->rho_d = 0;
    corner->force_unsat = 0;
    corner->z = 0;
    corner->x_tilde = 0;
    corner->x_tilde_dot = 0;
    corner->xr_ddot = 0;
    corner->force = 0;
    corner->saturated = 0u;
}

void frac_corner_init(frac_corner *corner, const frac_params *params, uint8_t index)
{
    corner->q = 0;
    corner->r = 0;
    corner->rho_hat = (params != NULL) ? params->rho_hat_initial : 0;
    corner->s_int = 0;
    corner->b = 0;
    corner->status = FRAC_STATUS_OK;
    corner_clear_diagnostics(corner);
    corner->index = (index < FRAC_N_CORNERS) ? index : 0u;
    corner->reserved[0] = 0u;
    corner->reserved[1] = 0u;
}

/* sat(s) of a value already formed in Q2.30, clamped to [-1, 1]. */
FRAC_ALWAYS_INLINE int32_t law_sat_q30(int32_t s_q30)
{
    return frac_clamp(s_q30, -Q30_ONE, Q30_ONE);
}

void frac_corner_step(frac_corner *corner, const frac_params *p, frac_mode_t mode, const frac_corner_input *in,
                      frac_corner_output *out)
{
    frac_status_t st = FRAC_STATUS_OK;
    const uint32_t i = (corner->index < FRAC_N_CORNERS) ? corner->index : 0u;
    const int adapt = (mode == FRAC_MODE_CONSTANT_GAINS) || (mode == FRAC_MODE_FUZZY);
    const int32_t delta = in->delta;         /* delta, Q1.31 m, see fixed-point.md */
    const int32_t delta_dot = in->delta_dot; /* delta_dot, Q5.27 m/s */
    const int32_t vel = in->velocity;        /* v, Q5.27 m/s */
    int32_t x_t;       /* x_tilde, Q4.28 m */
    int32_t xd_dot;    /* xd_dot, Q5.27 m/s */
    int32_t x_t_dot;   /* x_tilde_dot, Q5.27 m/s */
    int32_t xd_ddot;   /* xd_ddot, Q8.24 m/s^2 */
    int32_t z;         /* schedule input, Q2.30 */
    int32_t lam;       /* lambda, Q8.24 1/s */
    int32_t kd;        /* K_D, Q18.14 N s/m */
    int32_t sigma;     /* sigma, Q6.26 m/s */
    int32_t abs_sigma; /* |sigma|, Q6.26 m/s */
    int32_t xr_ddot;   /* xr_ddot, Q8.24 m/s^2 */
    int32_t n;         /* n = ||Y_r||, Q9.23 */
    int64_t m;         /* n sigma, 49 fraction bits */
    uint64_t w;        /* w = n |sigma|, 49 fraction bits */
    int32_t e;         /* E = exp(-gamma S), Q2.30 */
    int32_t rho_d;     /* rho_d, Q16.16 N */
    int32_t sat_v;     /* a saturation function value, Q2.30 */
    int32_t sum;       /* an intermediate sum or difference, format stated at each use */
    int32_t dd_hi;     /* delta_dot - b, the deflection rate above the damping split, Q5.27 m/s */
    int64_t u;         /* force accumulator, 2^-32 N */
    int64_t limit;     /* F_max, 2^-32 N */
    int64_t acc;
    int32_t force;     /* u_out, Q16.16 N */
    uint8_t saturated = 0u;

    /* ---- 1. tracking error from the filter states of the previous step ---- */
    /* x_tilde = -tau q - r: Q4.28 * Q3.29 and Q1.31 * 2^26 are both 2^-57;
     * |acc| <= 2^62 + 2^57. */
    acc = -frac_mul_wide_fast(p->tau, corner->q) - frac_mul_wide_fast(corner->r, (int32_t)1 << 26);
    x_t = frac_shr_rnd_sat32_fast(acc, 57u - FRAC_F_XT, &st);
    /* xd_dot = -(delta + x_tilde) / tau: Q4.28 * 1/tau (Q8.24) = 2^-52 -> Q5.27 */
    sum = frac_add_sat_fast(frac_shr_rnd_fast(delta, FRAC_F_DELTA - FRAC_F_XT), x_t, &st); /* delta + x_tilde, Q4.28 m */
    xd_dot = frac_shr_rnd_sat32_fast(-frac_mul_wide_fast(sum, p->inv_tau), 52u - FRAC_F_RATE, &st);
    /* x_tilde_dot = xd_dot - v, Q5.27 */
    x_t_dot = frac_sub_sat_fast(xd_dot, vel, &st);
    /* xd_ddot = (v - delta_dot - xd_dot) / tau: Q5.27 * Q8.24 = 2^-51 -> Q8.24 */
    sum = frac_sub_sat_fast(frac_sub_sat_fast(vel, delta_dot, &st), xd_dot, &st); /* v - delta_dot - xd_dot, Q5.27 m/s */
    xd_ddot = frac_shr_rnd_sat32_fast(frac_mul_wide_fast(sum, p->inv_tau), 51u - FRAC_F_ACC, &st);

    /* ---- 2. gains: Table 1 schedule or the constant pair ---- */
    z = frac_schedule_input(x_t, x_t_dot, p->sf1);
    if (mode == FRAC_MODE_FUZZY) {
        kd = frac_fam_lookup2(p->fam_lambda, p->fam_kd, z, &lam);
    } else {
        lam = p->constant_lambda;
        kd = p->constant_kd;
    }

    /* ---- 3. sigma (eq. 7) and xr_ddot (eq. 6) ---- */
    /* x_tilde_dot (Q5.27) * 2^25 and lambda (Q8.24) * x_tilde (Q4.28) are 2^-52; |acc| <= 2^56 + 2^62 */
    acc = frac_mul_wide_fast(x_t_dot, (int32_t)1 << 25) + frac_mul_wide_fast(lam, x_t);
    sigma = frac_shr_rnd_sat32_fast(acc, 52u - FRAC_F_SIGMA, &st);
    abs_sigma = frac_sat32_fast(frac_mag_u32(sigma), &st);
    /* xd_ddot (Q8.24) * 2^27 and lambda (Q8.24) * x_tilde_dot (Q5.27) are 2^-51; |acc| <= 2^58 + 2^62 */
    acc = frac_mul_wide_fast(xd_ddot, (int32_t)1 << 27) + frac_mul_wide_fast(lam, x_t_dot);
    xr_ddot = frac_shr_rnd_sat32_fast(acc, 51u - FRAC_F_ACC, &st);

    /* ---- 4. n = ||[delta, delta_dot, xr_ddot]|| (eq. 4), all three in Q9.23 ---- */
    n = frac_norm3_fast(frac_shr_rnd_fast(delta, FRAC_F_DELTA - FRAC_F_NORM),
                        frac_shr_rnd_fast(delta_dot, FRAC_F_RATE - FRAC_F_NORM),
                        frac_shr_rnd_fast(xr_ddot, FRAC_F_ACC - FRAC_F_NORM), &st);
    m = frac_mul_wide_fast(n, sigma); /* n sigma, Q9.23 * Q6.26 = 2^-49, exact */
    w = frac_mag_u64(m);

    /* ---- 5. force terms, each rounded once into 2^-32 N ----
     * Every product is <= 2^62 and every shift below is >= 7 bits, so each
     * term is < 2^55 and the sum of the seven cannot overflow int64.
     * The nominal damper is split at f_c (docs/control-law.md section 3):
     * C0 on the body band b = LPF(delta_dot), C0_hi on the rest delta_dot - b;
     * |delta_dot|, |b| <= 3.28 m/s (raw range), so |delta_dot - b| < 6.6 fits Q5.27. */
    dd_hi = frac_sub_sat_fast(delta_dot, corner->b, &st);
    u = frac_shr_rnd_i64_fast(frac_mul_wide_fast(p->k0[i], delta), 43u - FRAC_F_U);       /* K0 delta: Q20.12 * Q1.31 */
    u += frac_shr_rnd_i64_fast(frac_mul_wide_fast(p->c0[i], corner->b), 39u - FRAC_F_U);  /* C0 b: Q20.12 * Q5.27 */
    u += frac_shr_rnd_i64_fast(frac_mul_wide_fast(p->c0_hi[i], dd_hi), 39u - FRAC_F_U);   /* C0_hi (delta_dot - b) */
    u += frac_shr_rnd_i64_fast(frac_mul_wide_fast(p->m0[i], xr_ddot), 40u - FRAC_F_U);    /* M0 xr_ddot: Q16.16 * Q8.24 */
    u += frac_shr_rnd_i64_fast(frac_mul_wide_fast(kd, sigma), 40u - FRAC_F_U);            /* K_D sigma: Q18.14 * Q6.26 */

    /* u_p = rho_hat n sat(n sigma / eps_p) (eq. 15) */
    if (w <= (uint64_t)p->eps_p) {
        /* inside the layer: |n sigma| <= eps_p < 1, so it fits Q2.30 */
        const int32_t m30 = (int32_t)frac_shr_rnd_i64_fast(m, FRAC_F_M - FRAC_F_Z);                       /* Q2.30 */
        const int32_t rn = frac_shr_rnd_sat32_fast(frac_mul_wide_fast(corner->rho_hat, n), 49u - FRAC_F_N, &st); /* rho_hat n, Q16.16 N */
        sat_v = law_sat_q30(frac_shr_rnd_sat32_fast(frac_mul_wide_fast(m30, p->inv_eps_p), 46u - FRAC_F_Z, &st));
        u += frac_shr_rnd_i64_fast(frac_mul_wide_fast(rn, sat_v), 46u - FRAC_F_U); /* Q16.16 * Q2.30 */
    } else {
        const int64_t rn = frac_shr_rnd_i64_fast(frac_mul_wide_fast(corner->rho_hat, n), 49u - FRAC_F_U); /* Q6.26 * Q9.23 */
        u += (sigma < 0) ? -rn : rn;
    }

    /* u_d = (rho_d1 + rho_d2) sat(sigma / eps_d) (eqs. 12, 13) with S of the previous step */
    e = frac_exp_neg_fast(frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->gamma, corner->s_int), 42u - FRAC_F_N, &st)); /* gamma S, Q16.16 */
    /* rho_d = B1 |sigma| + (psi^2/gamma)(E - E^2): Q16.16 * Q6.26 = 2^-42, Q16.16 * Q2.30 = 2^-46;
     * E - E^2 in [0, 1/4] (Q2.30), |acc| <= 2^62 + 2^55 */
    sum = e - (int32_t)frac_shr_rnd_i64_fast(frac_mul_wide_fast(e, e), FRAC_F_Z); /* E - E^2, Q2.30 */
    acc = frac_mul_wide_fast(p->b1, abs_sigma) + frac_shr_rnd_i64_fast(frac_mul_wide_fast(p->psi2_over_gamma, sum), 46u - 42u);
    rho_d = frac_shr_rnd_sat32_fast(acc, 42u - FRAC_F_N, &st);
    if (abs_sigma >= p->eps_d) {
        sat_v = (sigma < 0) ? -Q30_ONE : Q30_ONE;
    } else {
        sat_v = law_sat_q30(frac_shr_rnd_sat32_fast(frac_mul_wide_fast(sigma, p->inv_eps_d), 42u - FRAC_F_Z, &st)); /* Q6.26 * Q16.16 */
    }
    u += frac_shr_rnd_i64_fast(frac_mul_wide_fast(rho_d, sat_v), 46u - FRAC_F_U); /* Q16.16 * Q2.30 */

    /* ---- 6. output: clamp once ---- */
    limit = (int64_t)p->force_limit * ((int64_t)1 << (FRAC_F_U - FRAC_F_N));
    if (u > limit) {
        acc = limit;
        saturated = 1u;
    } else if (u < -limit) {
        acc = -limit;
        saturated = 1u;
    } else {
        acc = u;
    }
    force = (int32_t)frac_shr_rnd_i64_fast(acc, FRAC_F_U - FRAC_F_N); /* |force| <= F_max, Q16.16 N */
    if (adapt == 0) {
        force = 0;
        saturated = 0u;
    }
    if (saturated != 0u) {
        st |= FRAC_LAW_STATUS_FORCE_LIMITED;
    }
    out->force = force;
    out->force_raw = frac_force_to_raw(force);
    out->saturated = saturated;
    out->reserved = 0u;

    corner->sigma = sigma;
    corner->lambda = lam;
    corner->kd = kd;
    corner->rho_d = rho_d;
    corner->force_unsat = frac_shr_rnd_sat32_fast(u, FRAC_F_U - FRAC_F_KD, &st); /* Q18.14 N */
    corner->z = z;
    corner->x_tilde = x_t;
    corner->x_tilde_dot = x_t_dot;
    corner->xr_ddot = xr_ddot;
    corner->force = force;
    corner->saturated = saturated;

    /* ---- 7. adaptation (eq. 14, projection, leakage) and S (eq. 13) ---- */
    if (adapt != 0) {
        int32_t rho = corner->rho_hat; /* Q6.26 */
        int32_t s_new;                 /* Q6.26 m */
        if (w > (uint64_t)p->eps_p) {
            /* w in Q16.16 (w <= 2^62 -> <= 2^29 after the shift); T alpha1 w: Q-4.36 * Q16.16 = 2^-52 */
            const int32_t w16 = (int32_t)frac_shr_rnd_i64_fast((int64_t)w, FRAC_F_M - FRAC_F_N);
            rho = frac_add_sat_fast(rho, frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->t_alpha1, w16), 52u - FRAC_F_SIGMA, &st), &st);
        }
        /* leakage T l rho: Q-4.36 * Q6.26 = 2^-62 (skipped when l = 0, the paper's law) */
        if (p->t_leak != 0) {
            rho = frac_sub_sat_fast(rho, frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->t_leak, rho), 62u - FRAC_F_SIGMA, &st), &st);
        }
        if (rho > p->rho_hat_max) {
            rho = p->rho_hat_max;
            st |= FRAC_LAW_STATUS_RHO_LIMITED;
        } else if (rho < 0) {
            rho = 0;
        }
        corner->rho_hat = rho;
        /* S += T |sigma|: Q-4.36 * Q6.26 = 2^-62 */
        s_new = frac_add_sat_fast(corner->s_int, frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->period, abs_sigma), 62u - FRAC_F_SIGMA, &st), &st);
        if (s_new >= p->s_max) {
            s_new = p->s_max;
            st |= FRAC_LAW_STATUS_S_LIMITED;
        }
        corner->s_int = s_new;
    }

    /* ---- 8. reference filters (every mode), exact ZOH step x += beta (u - x) ----
     * q: v - q in Q4.28 (|v - q| < 8 m/s: v from the raw range, q a mean of past v);
     * beta (Q1.31) times it is 2^-59 -> increment rounded to Q3.29. */
    sum = frac_shr_rnd_sat32_fast((int64_t)vel * 4 - (int64_t)corner->q, 1u, &st); /* v - q, Q4.28 m/s */
    corner->q = frac_add_sat_fast(corner->q, frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->beta, sum), 59u - FRAC_F_QV, &st), &st);
    /* r: delta - r in Q2.30 (|delta - r| < 2 m); beta times it is 2^-61 -> Q1.31 */
    sum = frac_shr_rnd_sat32_fast((int64_t)delta - (int64_t)corner->r, 1u, &st); /* delta - r, Q2.30 m */
    corner->r = frac_add_sat_fast(corner->r, frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->beta, sum), 61u - FRAC_F_DELTA, &st), &st);
    /* b: beta_c (Q1.31) * (delta_dot - b) (Q5.27) is 2^-58 -> increment rounded to Q5.27; b stays
     * within the range of delta_dot (a convex combination), and b = 0 for ever when beta_c = 0. */
    corner->b = frac_add_sat_fast(corner->b, frac_shr_rnd_sat32_fast(frac_mul_wide_fast(p->beta_c, dd_hi), 58u - FRAC_F_RATE, &st), &st);

    corner->status |= st;
}

/* ------------------------------------------------------------------------ */
/* Four corners                                                              */
/* ------------------------------------------------------------------------ */

frac_status_t frac_controller_init(frac_controller *ctrl, const frac_params *params)
{
    uint32_t i;
    const frac_status_t check = frac_params_check(params);

    ctrl->params = (check == FRAC_STATUS_OK) ? params : NULL;
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        frac_corner_init(&ctrl->corner[i], ctrl->params, (uint8_t)i);
    }
    ctrl->status = check;
    ctrl->mode = FRAC_MODE_PASSIVE;
    ctrl->reserved[0] = 0u;
    ctrl->reserved[1] = 0u;
    ctrl->reserved[2] = 0u;
    return check;
}

frac_status_t frac_controller_set_mode(frac_controller *ctrl, frac_mode_t mode)
{
    if ((mode != FRAC_MODE_PASSIVE) && (mode != FRAC_MODE_CONSTANT_GAINS) && (mode != FRAC_MODE_FUZZY)) {
        frac_status_raise(&ctrl->status, FRAC_LAW_STATUS_BAD_MODE);
        return FRAC_LAW_STATUS_BAD_MODE;
    }
    ctrl->mode = mode;
    return FRAC_STATUS_OK;
}

void frac_controller_reset_adaptation(frac_controller *ctrl)
{
    uint32_t i;
    const int32_t rho0 = (ctrl->params != NULL) ? ctrl->params->rho_hat_initial : 0;
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        ctrl->corner[i].rho_hat = rho0;
        ctrl->corner[i].s_int = 0;
    }
}

void frac_controller_reset(frac_controller *ctrl)
{
    uint32_t i;
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        frac_corner *c = &ctrl->corner[i];
        c->q = 0;
        c->r = 0;
        c->b = 0;
        corner_clear_diagnostics(c);
    }
    frac_controller_reset_adaptation(ctrl);
}

void frac_controller_step(frac_controller *ctrl, const frac_corner_input in[FRAC_N_CORNERS],
                          frac_corner_output out[FRAC_N_CORNERS])
{
    uint32_t i;
    if (ctrl->params == NULL) {
        for (i = 0u; i < FRAC_N_CORNERS; i++) {
            out[i].force = 0;
            out[i].force_raw = 0;
            out[i].saturated = 0u;
            out[i].reserved = 0u;
        }
        frac_status_raise(&ctrl->status, FRAC_LAW_STATUS_BAD_PARAMS);
        return;
    }
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        frac_corner_step(&ctrl->corner[i], ctrl->params, ctrl->mode, &in[i], &out[i]);
    }
}

frac_status_t frac_controller_status(const frac_controller *ctrl)
{
    uint32_t i;
    frac_status_t st = ctrl->status;
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        st |= ctrl->corner[i].status;
    }
    return st;
}

void frac_controller_clear_status(frac_controller *ctrl)
{
    uint32_t i;
    ctrl->status = (ctrl->params == NULL) ? FRAC_LAW_STATUS_BAD_PARAMS : FRAC_STATUS_OK;
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        ctrl->corner[i].status = FRAC_STATUS_OK;
    }
}
