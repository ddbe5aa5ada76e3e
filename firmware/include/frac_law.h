/**
 * @file frac_law.h
 * @brief The fixed-point FRAC control law (docs/control-law.md sections 2-4).
 *
 * Integer-only C99: no float, no libm, no heap, no global mutable state. All
 * state lives in the context structs below, passed by pointer; the parameters
 * are one const frac_params (firmware/generated/frac_calibration.h gives the
 * default calibration's, the Python SIL binding builds its own from a TOML).
 *
 * Formats: every field names its row of the signal table in
 * docs/fixed-point.md ("## Signals"); the FRAC_F_* macros below are the
 * fraction bits of each format and are the one definition the code uses.
 *
 * Per step and corner (docs/control-law.md section 3, in this order):
 *   1. output from the states of the previous step (filters q, r; rho_hat; S),
 *   2. adaptation of rho_hat and S (not in passive mode),
 *   3. the reference filters q, r and the damping-split filter b (in every mode).
 *
 * Edges: every intermediate that can leave its format saturates and ORs
 * FRAC_STATUS_SATURATED into the corner's sticky status; with the default
 * calibration and any raw sensor value (full int16 range) no intermediate
 * saturates (the ranges in docs/fixed-point.md bound them), only the output
 * clamp (FRAC_LAW_STATUS_FORCE_LIMITED) and the two projections act.
 */
#ifndef FRAC_LAW_H
#define FRAC_LAW_H

#include <stdint.h>

#include "frac_fixed.h"
#include "frac_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Versions and sizes                                                        */
/* ------------------------------------------------------------------------ */

/** Layout/semantics version of frac_params and the context structs (ABI). */
#define FRAC_LAW_ABI_VERSION 2u

/** frac_params.version must equal this (detects stale or foreign params). */
#define FRAC_PARAMS_VERSION 0x46524102u /* "FRA" 2: c0_hi, beta_c (damping split) */

/** The corners, in the contract's order (every per-corner array of the library is indexed by these). */
enum { FRAC_CORNER_FL = 0, FRAC_CORNER_FR = 1, FRAC_CORNER_RL = 2, FRAC_CORNER_RR = 3 };
#define FRAC_N_CORNERS 4u /**< FL, FR, RL, RR: the one corner count of the C code */

/**
 * FRAC_STATIC_ASSERT(cond, name) — a compile-time check in C99 (no _Static_assert
 * before C11): a file-scope typedef of an array whose size is negative when cond
 * is false. name must be unique in the file.
 */
#define FRAC_STATIC_ASSERT(cond, name) typedef char frac_static_assert_##name[(cond) ? 1 : -1]
FRAC_STATIC_ASSERT(FRAC_CORNER_RR + 1 == FRAC_N_CORNERS, corner_enum_covers_every_corner);

/** FAM tables: 2^FRAC_FAM_INDEX_BITS intervals on z in [-1, 1]. */
#define FRAC_FAM_INDEX_BITS 8u
#define FRAC_FAM_POINTS ((1u << FRAC_FAM_INDEX_BITS) + 1u) /**< 257 */

/* ------------------------------------------------------------------------ */
/* Fraction bits of the law's formats (docs/fixed-point.md, "Signals")       */
/* ------------------------------------------------------------------------ */

#define FRAC_F_DELTA 31u  /**< delta, r: Q1.31 m */
#define FRAC_F_RATE 27u   /**< delta_dot, v, xd_dot, x_tilde_dot: Q5.27 m/s */
#define FRAC_F_QV 29u     /**< filter state q: Q3.29 m/s */
#define FRAC_F_XT 28u     /**< x_tilde: Q4.28 m; tau: Q4.28 s */
#define FRAC_F_ACC 24u    /**< xd_ddot, xr_ddot: Q8.24 m/s^2; lambda, 1/tau: Q8.24 1/s */
#define FRAC_F_SIGMA 26u  /**< sigma: Q6.26 m/s; rho_hat: Q6.26; S: Q6.26 m; eps_d */
#define FRAC_F_NORM 23u   /**< n = ||Y_r||: Q9.23 */
#define FRAC_F_M 49u      /**< n*sigma and eps_p: int64 with 49 fraction bits */
#define FRAC_F_Z 30u      /**< z: Q2.30; saturation functions: Q2.30 */
#define FRAC_F_N 16u      /**< forces, rho_d, w, gains B1, psi^2/gamma, gamma, SF1, 1/eps: Q16.16 */
#define FRAC_F_KD 14u     /**< K_D: Q18.14 N s/m; unsaturated force: Q18.14 N */
#define FRAC_F_K0 12u     /**< K0: Q20.12 N/m; C0: Q20.12 N s/m (M0: Q16.16 kg) */
#define FRAC_F_DT 36u     /**< T, T*alpha1, T*leak: Q-4.36 (value * 2^36 in an int32) */
#define FRAC_F_BETA 31u   /**< beta: Q1.31 */
#define FRAC_F_U 32u      /**< force accumulator: int64 with 32 fraction bits, N */

/* ------------------------------------------------------------------------ */
/* Raw sensor and actuator units (dbc/frac.dbc)                              */
/* ------------------------------------------------------------------------ */

/*
 * Raw -> internal conversion: value = round_half_up(raw * C / 2^S).
 * C = round(LSB * 2^(F + S)) with the DBC's LSB (5e-6 m, 1e-4 m/s):
 *   deflection  5e-6 * 2^47 = 703687441.78 -> 703687442, S = 16 -> Q1.31
 *   rate, vel.  1e-4 * 2^42 = 439804651.11 -> 439804651, S = 15 -> Q5.27
 * Error including the constant's own rounding: <= 0.5 + 0.12 LSB (deflection),
 * <= 0.5 + 0.11 LSB (rate, velocity) of the output format. The Python tests
 * check C against the DBC factors (frac_abi_* export).
 */
#define FRAC_RAW_DEFLECTION_MUL 703687442
#define FRAC_RAW_DEFLECTION_SHIFT 16u
#define FRAC_RAW_RATE_MUL 439804651
#define FRAC_RAW_RATE_SHIFT 15u

/**
 * Actuator frame force limit, N: ActuatorCmd.Force* are 13-bit signed raw, 1 N per LSB, declared
 * range +-FRAC_FORCE_RAW_MAX (dbc/frac.dbc). The one C home of the number; the SIL binding checks
 * it against the DBC at load (FRAC_FORCE_RAW_MAX in the frac_abi_* table).
 */
#define FRAC_FORCE_RAW_MAX 4000

/* ------------------------------------------------------------------------ */
/* Modes and status flags                                                    */
/* ------------------------------------------------------------------------ */

/** Control mode (same raw values as EcuStatus.Mode / TesterCmd.ModeRequest). */
typedef uint8_t frac_mode_t;
#define FRAC_MODE_PASSIVE ((frac_mode_t)0u)        /**< 0 N out, filters run, adaptation frozen */
#define FRAC_MODE_CONSTANT_GAINS ((frac_mode_t)1u) /**< constant lambda, K_D: params constant_lambda, constant_kd */
#define FRAC_MODE_FUZZY ((frac_mode_t)2u)          /**< Table 1 schedule (default of the reference) */

/** The output was clamped to +-F_max this step or earlier (sticky). */
#define FRAC_LAW_STATUS_FORCE_LIMITED ((frac_status_t)1u << (FRAC_STATUS_FIRST_FREE_BIT + 0u))
/** rho_hat reached the projection bound rho_hat_max. */
#define FRAC_LAW_STATUS_RHO_LIMITED ((frac_status_t)1u << (FRAC_STATUS_FIRST_FREE_BIT + 1u))
/** S = int |sigma| dt reached its clamp S_max. */
#define FRAC_LAW_STATUS_S_LIMITED ((frac_status_t)1u << (FRAC_STATUS_FIRST_FREE_BIT + 2u))
/** frac_controller_init refused the params (NULL, wrong version, out of range): output is 0 N. */
#define FRAC_LAW_STATUS_BAD_PARAMS ((frac_status_t)1u << (FRAC_STATUS_FIRST_FREE_BIT + 3u))
/** frac_controller_set_mode got an unknown mode; the mode was left unchanged. */
#define FRAC_LAW_STATUS_BAD_MODE ((frac_status_t)1u << (FRAC_STATUS_FIRST_FREE_BIT + 4u))

/* ------------------------------------------------------------------------ */
/* Parameters (all integers; computed in Python from the calibration)        */
/* ------------------------------------------------------------------------ */

/**
 * Everything the law needs, as integers in the formats named per field
 * (docs/fixed-point.md, "Parameters"). Built by
 * host/frac/codegen/calibration_header.py (firmware/generated/frac_calibration.c)
 * or at run time by the SIL binding with the same code.
 */
typedef struct frac_params {
    uint32_t version;          /**< FRAC_PARAMS_VERSION */
    int32_t beta;              /**< beta = 1 - exp(-T/tau0), Q1.31 */
    int32_t beta_c;            /**< beta_c = 1 - exp(-2 pi f_c T) of the damping split, Q1.31, in [0, 1); 0 = no split */
    int32_t tau;               /**< tau0, Q4.28 s */
    int32_t inv_tau;           /**< 1/tau0, Q8.24 1/s */
    int32_t sf1;               /**< SF1, Q16.16 1/s */
    int32_t constant_lambda;   /**< lambda of the constant-gains mode, Q8.24 1/s */
    int32_t constant_kd;       /**< K_D of the constant-gains mode, Q18.14 N s/m */
    int32_t eps_d;             /**< eps_d, Q6.26 m/s (sigma's format) */
    int32_t inv_eps_d;         /**< 1/eps_d, Q16.16 s/m */
    int32_t inv_eps_p;         /**< 1/eps_p, Q16.16 */
    int32_t period;            /**< T, Q-4.36 s */
    int32_t t_alpha1;          /**< T*alpha1, Q-4.36 */
    int32_t t_leak;            /**< T*leakage, Q-4.36 */
    int32_t gamma;             /**< gamma, Q16.16 1/m */
    int32_t psi2_over_gamma;   /**< psi^2/gamma, Q16.16 N */
    int32_t b1;                /**< B1, Q16.16 N s/m */
    int32_t rho_hat_initial;   /**< rho_hat(0), Q6.26 */
    int32_t rho_hat_max;       /**< projection bound, Q6.26 */
    int32_t s_max;             /**< clamp of S, Q6.26 m */
    int32_t force_limit;       /**< F_max, Q16.16 N, an integer number of newtons <= FRAC_FORCE_RAW_MAX */
    int32_t k0[FRAC_N_CORNERS]; /**< K0 per corner, Q20.12 N/m */
    int32_t c0[FRAC_N_CORNERS]; /**< C0 per corner, below the damping split (on b = LPF(delta_dot)), Q20.12 N s/m */
    int32_t c0_hi[FRAC_N_CORNERS]; /**< C0 above the damping split (on delta_dot - b), Q20.12 N s/m */
    int32_t m0[FRAC_N_CORNERS]; /**< M0 per corner, Q16.16 kg */
    uint32_t reserved;         /**< 0: keeps eps_p on an 8-byte boundary without implicit padding */
    int64_t eps_p;             /**< eps_p in n*sigma's format (49 fraction bits) */
    const int32_t *fam_lambda; /**< FRAC_FAM_POINTS values of lambda(z), Q8.24 1/s */
    const int32_t *fam_kd;     /**< FRAC_FAM_POINTS values of K_D(z), Q18.14 N s/m */
} frac_params;

/* ------------------------------------------------------------------------ */
/* Inputs, outputs, context                                                  */
/* ------------------------------------------------------------------------ */

/** One corner's measurements in the law's formats (frac_input_from_raw). */
typedef struct frac_corner_input {
    int32_t delta;     /**< delta, Q1.31 m, see fixed-point.md */
    int32_t delta_dot; /**< delta_dot, Q5.27 m/s, see fixed-point.md */
    int32_t velocity;  /**< v, Q5.27 m/s, see fixed-point.md */
} frac_corner_input;

/** One corner's command. */
typedef struct frac_corner_output {
    int32_t force;     /**< u_out, Q16.16 N, within +-F_max (0 in passive mode) */
    int16_t force_raw; /**< frac_force_to_raw(force): integer N for the actuator frame */
    uint8_t saturated; /**< 1 if |u| > F_max this step (the clamp acted) */
    uint8_t reserved;  /**< 0 */
} frac_corner_output;

/** State and last-step diagnostics of one corner. */
typedef struct frac_corner {
    /* states */
    int32_t q;           /**< q = LPF(v), Q3.29 m/s, see fixed-point.md */
    int32_t r;           /**< r = LPF(delta), Q1.31 m, see fixed-point.md */
    int32_t rho_hat;     /**< rho_hat, Q6.26, in [0, rho_hat_max], see fixed-point.md */
    int32_t s_int;       /**< S = int |sigma| dt, Q6.26 m, in [0, S_max], see fixed-point.md */
    int32_t b;           /**< b = LPF_fc(delta_dot), body-band deflection rate, Q5.27 m/s, see fixed-point.md */
    frac_status_t status; /**< sticky FRAC_STATUS_* / FRAC_LAW_STATUS_* flags */
    /* diagnostics of the last step (before the state update) */
    int32_t sigma;       /**< sigma, Q6.26 m/s, see fixed-point.md */
    int32_t lambda;      /**< lambda used, Q8.24 1/s, see fixed-point.md */
    int32_t kd;          /**< K_D used, Q18.14 N s/m, see fixed-point.md */
    int32_t rho_d;       /**< rho_d = rho_d1 + rho_d2, Q16.16 N, see fixed-point.md */
    int32_t force_unsat; /**< u before the clamp, Q18.14 N, see fixed-point.md */
    int32_t z;           /**< schedule input z, Q2.30, see fixed-point.md */
    int32_t x_tilde;     /**< x_tilde, Q4.28 m, see fixed-point.md */
    int32_t x_tilde_dot; /**< x_tilde_dot, Q5.27 m/s, see fixed-point.md */
    int32_t xr_ddot;     /**< xr_ddot, Q8.24 m/s^2, see fixed-point.md */
    int32_t force;       /**< u_out, Q16.16 N, see fixed-point.md */
    uint8_t saturated;   /**< 1 if the output clamp acted this step */
    uint8_t index;       /**< corner 0..3 (FL, FR, RL, RR): selects K0, C0, M0 */
    uint8_t reserved[2];
} frac_corner;

/** Four corners, their mode and parameters. */
typedef struct frac_controller {
    const frac_params *params; /**< NULL after a refused init: output 0 N */
    frac_corner corner[FRAC_N_CORNERS];
    frac_status_t status;      /**< controller-level sticky flags (BAD_PARAMS, BAD_MODE) */
    frac_mode_t mode;          /**< FRAC_MODE_* */
    uint8_t reserved[3];
} frac_controller;

/* ------------------------------------------------------------------------ */
/* API                                                                       */
/* ------------------------------------------------------------------------ */

/**
 * frac_input_from_raw — DBC raw integers -> the law's input formats.
 *
 * deflection_raw: 5e-6 m per LSB -> Q1.31 m; rate_raw, velocity_raw: 1e-4 m/s
 * per LSB -> Q5.27 m/s. Integer arithmetic only: 32 x 32 -> 64 product by
 * FRAC_RAW_*_MUL, round half up by FRAC_RAW_*_SHIFT. Every int16 value is in
 * range (full scale +-0.16384 m, +-3.2768 m/s); no status.
 */
frac_corner_input frac_input_from_raw(int16_t deflection_raw, int16_t rate_raw, int16_t velocity_raw);

/**
 * frac_force_to_raw — Q16.16 N -> integer newtons of the actuator frame.
 *
 * Rounding: half up (2.5 N -> 3, -2.5 N -> -2), the library's one rule.
 * Saturation: clamped to +-FRAC_FORCE_RAW_MAX (the DBC's declared range), no
 * flag (frac_corner_step has already clamped to F_max <= FRAC_FORCE_RAW_MAX,
 * an integer, so for its outputs the clamp never acts).
 */
int16_t frac_force_to_raw(int32_t force_q16);

/**
 * frac_controller_init — bind params, zero every state, mode passive.
 *
 * States: q = r = b = 0, rho_hat = rho_hat(0), S = 0, diagnostics 0, statuses 0.
 * The params are checked (version, table pointers, the ranges listed in
 * docs/fixed-point.md "Parameters"); if they are refused, ctrl->params is
 * NULL, every step outputs 0 N, and FRAC_LAW_STATUS_BAD_PARAMS is returned
 * and kept in ctrl->status. Returns FRAC_STATUS_OK otherwise.
 */
frac_status_t frac_controller_init(frac_controller *ctrl, const frac_params *params);

/** frac_params_check — FRAC_STATUS_OK, or FRAC_LAW_STATUS_BAD_PARAMS for params init would refuse. */
frac_status_t frac_params_check(const frac_params *params);

/**
 * frac_controller_set_mode — FRAC_MODE_PASSIVE / CONSTANT_GAINS / FUZZY.
 * States are kept (switching is bumpless in x_tilde). An unknown mode leaves
 * the mode unchanged, sets FRAC_LAW_STATUS_BAD_MODE in ctrl->status and
 * returns it; FRAC_STATUS_OK otherwise.
 */
frac_status_t frac_controller_set_mode(frac_controller *ctrl, frac_mode_t mode);

/** Tester command "reset adaptation": rho_hat <- rho_hat(0), S <- 0 at every corner; filters kept. */
void frac_controller_reset_adaptation(frac_controller *ctrl);

/** Every corner state back to its init value (filters too); mode, params and statuses kept. */
void frac_controller_reset(frac_controller *ctrl);

/**
 * frac_controller_step — one control period for the four corners.
 * in[i], out[i]: corner i (FL, FR, RL, RR). With refused params: out = 0 N.
 */
void frac_controller_step(frac_controller *ctrl, const frac_corner_input in[FRAC_N_CORNERS],
                          frac_corner_output out[FRAC_N_CORNERS]);

/** OR of the controller's and every corner's sticky status. */
frac_status_t frac_controller_status(const frac_controller *ctrl);

/** Clear the controller's and every corner's sticky status (the caller has acted on it). */
void frac_controller_clear_status(frac_controller *ctrl);

/** frac_corner_init — zero a corner's states (rho_hat = params->rho_hat_initial) and set its index (0..3). */
void frac_corner_init(frac_corner *corner, const frac_params *params, uint8_t index);

/**
 * frac_corner_step — one period of one corner (docs/control-law.md section 3).
 * params must have passed frac_params_check; corner->index selects K0, C0, M0.
 * mode: FRAC_MODE_*; an unknown value acts as passive.
 */
void frac_corner_step(frac_corner *corner, const frac_params *params, frac_mode_t mode,
                      const frac_corner_input *in, frac_corner_output *out);

/* ------------------------------------------------------------------------ */
/* Gain schedule (frac_fam.c), public for the tests and the SIL binding       */
/* ------------------------------------------------------------------------ */

/**
 * frac_schedule_input — z = clamp((-x_tilde_dot / x_tilde) / SF1, -1, 1), Q2.30.
 *
 * Inputs: x_tilde Q4.28 m, x_tilde_dot Q5.27 m/s, sf1 Q16.16 1/s (> 0).
 * Saturated-division rule (docs/control-law.md section 4): if
 * |x_tilde_dot| >= SF1 |x_tilde| (exact 64-bit comparison; includes
 * x_tilde = 0 and 0/0) no division is made and z = +1 if
 * -x_tilde_dot * x_tilde >= 0, else -1. Otherwise one division
 * (frac_ratio_q30_fast, frac_fixed.h) with error <= 0.5 LSB + 2^-31 relative.
 */
int32_t frac_schedule_input(int32_t x_tilde, int32_t x_tilde_dot, int32_t sf1);

/**
 * frac_fam_lookup — table value at z by shift indexing and linear interpolation.
 *
 * table: FRAC_FAM_POINTS values at z_k = -1 + 2k/2^FRAC_FAM_INDEX_BITS.
 * z (Q2.30) is clamped to [-1, 1]; u = z + 1 (Q1.31 as uint32, 0..2^31);
 * k = u >> 23, f = u mod 2^23; result = t[k] + round_half_up((t[k+1] - t[k]) f / 2^23),
 * exact at the nodes (and t[256] at z = 1). Output: the table's format.
 */
int32_t frac_fam_lookup(const int32_t *table, int32_t z);

/** frac_fam_lookup of two tables at one z (one index computation): returns table_b's value, table_a's in *value_a. */
int32_t frac_fam_lookup2(const int32_t *table_a, const int32_t *table_b, int32_t z, int32_t *value_a);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_LAW_H */
