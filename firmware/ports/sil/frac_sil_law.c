/**
 * @file frac_sil_law.c
 * @brief The host shared-library port, law part: batch entry points of the
 *        control law for software-in-the-loop runs, and the ABI layout export
 *        the Python binding (host/frac/sil/abi.py) checks at load.
 *
 * Portable C99, built into libfrac_sil.so only (FRAC_SIL_SOURCES of
 * firmware/cmake/frac_sources.cmake), never into an ECU image. The batch
 * functions loop over cars in C so that Python makes one call per control
 * period for every car.
 *
 * Raw layout of frac_sil_step_batch: raw[(car * 4 + corner) * 3 + j] with
 * j = 0 deflection, 1 deflection rate, 2 velocity (DBC raw integers);
 * force_raw[car * 4 + corner] receives the actuator frame's integer newtons,
 * exactly what frac_controller_step gives an ECU for the same frames.
 *
 * The output stage of the ECU (frac_output.h: slew limit, ramps on mode change
 * and adaptation reset) is a batch of its own, frac_sil_output_*_batch, over
 * one frac_output_state per corner: the frac-fixed controller runs the law and
 * then the output stage, so that it commands what the ECU commands.
 */
#include <stddef.h>
#include <stdint.h>

#include "frac_law.h"
#include "frac_output.h"

/* ------------------------------------------------------------------------ */
/* Prototypes (exported; no header: the only client is the ctypes binding)   */
/* ------------------------------------------------------------------------ */

uint32_t frac_abi_version(void);
uint32_t frac_abi_count(void);
const char *frac_abi_name(uint32_t index);
int64_t frac_abi_value(uint32_t index);
frac_status_t frac_sil_init_batch(frac_controller *ctrls, size_t n, const frac_params *params);
frac_status_t frac_sil_set_mode_batch(frac_controller *ctrls, size_t n, uint8_t mode);
void frac_sil_reset_batch(frac_controller *ctrls, size_t n);
void frac_sil_reset_adaptation_batch(frac_controller *ctrls, size_t n);
frac_status_t frac_sil_step_batch(frac_controller *ctrls, size_t n, const int16_t *raw, int16_t *force_raw);
void frac_sil_inputs_from_raw(const int16_t *raw, size_t n_corners, int32_t *inputs);
void frac_sil_fam_batch(const frac_params *params, const int32_t *z, size_t n, int32_t *lambda, int32_t *kd);
void frac_sil_schedule_batch(const int32_t *x_tilde, const int32_t *x_tilde_dot, size_t n, int32_t sf1, int32_t *z);
frac_status_t frac_sil_params_check(const frac_params *params);
void frac_sil_output_init_batch(frac_output_state *states, size_t n_corners);
void frac_sil_output_ramp_batch(frac_output_state *states, size_t n_corners);
void frac_sil_output_step_batch(frac_output_state *states, size_t n_corners, const int16_t *target, int16_t *force_raw);

/* ------------------------------------------------------------------------ */
/* ABI layout                                                                */
/* ------------------------------------------------------------------------ */

typedef struct {
    const char *name;
    int64_t value;
} frac_abi_entry;

#define ABI_SIZE(type) { "sizeof(" #type ")", (int64_t)sizeof(type) }
#define ABI_FIELD(type, field) { #type "." #field, (int64_t)offsetof(type, field) }
#define ABI_CONST(name) { #name, (int64_t)(name) }

static const frac_abi_entry k_abi[] = {
    ABI_CONST(FRAC_LAW_ABI_VERSION),
    ABI_CONST(FRAC_PARAMS_VERSION),
    ABI_CONST(FRAC_N_CORNERS),
    ABI_CONST(FRAC_FAM_INDEX_BITS),
    ABI_CONST(FRAC_FAM_POINTS),
    ABI_CONST(FRAC_F_DELTA),
    ABI_CONST(FRAC_F_RATE),
    ABI_CONST(FRAC_F_QV),
    ABI_CONST(FRAC_F_XT),
    ABI_CONST(FRAC_F_ACC),
    ABI_CONST(FRAC_F_SIGMA),
    ABI_CONST(FRAC_F_NORM),
    ABI_CONST(FRAC_F_M),
    ABI_CONST(FRAC_F_Z),
    ABI_CONST(FRAC_F_N),
    ABI_CONST(FRAC_F_KD),
    ABI_CONST(FRAC_F_K0),
    ABI_CONST(FRAC_F_DT),
    ABI_CONST(FRAC_F_BETA),
    ABI_CONST(FRAC_F_U),
    ABI_CONST(FRAC_RAW_DEFLECTION_MUL),
    ABI_CONST(FRAC_RAW_DEFLECTION_SHIFT),
    ABI_CONST(FRAC_RAW_RATE_MUL),
    ABI_CONST(FRAC_RAW_RATE_SHIFT),
    ABI_CONST(FRAC_FORCE_RAW_MAX),
    ABI_CONST(FRAC_MODE_PASSIVE),
    ABI_CONST(FRAC_MODE_CONSTANT_GAINS),
    ABI_CONST(FRAC_MODE_FUZZY),
    ABI_CONST(FRAC_STATUS_SATURATED),
    ABI_CONST(FRAC_LAW_STATUS_FORCE_LIMITED),
    ABI_CONST(FRAC_LAW_STATUS_RHO_LIMITED),
    ABI_CONST(FRAC_LAW_STATUS_S_LIMITED),
    ABI_CONST(FRAC_LAW_STATUS_BAD_PARAMS),
    ABI_CONST(FRAC_LAW_STATUS_BAD_MODE),
    ABI_CONST(FRAC_OUTPUT_SLEW_N),
    ABI_CONST(FRAC_OUTPUT_RAMP_N),
    ABI_SIZE(frac_params),
    ABI_FIELD(frac_params, version),
    ABI_FIELD(frac_params, beta),
    ABI_FIELD(frac_params, beta_c),
    ABI_FIELD(frac_params, tau),
    ABI_FIELD(frac_params, inv_tau),
    ABI_FIELD(frac_params, sf1),
    ABI_FIELD(frac_params, constant_lambda),
    ABI_FIELD(frac_params, constant_kd),
    ABI_FIELD(frac_params, eps_d),
    ABI_FIELD(frac_params, inv_eps_d),
    ABI_FIELD(frac_params, inv_eps_p),
    ABI_FIELD(frac_params, period),
    ABI_FIELD(frac_params, t_alpha1),
    ABI_FIELD(frac_params, t_leak),
    ABI_FIELD(frac_params, gamma),
    ABI_FIELD(frac_params, psi2_over_gamma),
    ABI_FIELD(frac_params, b1),
    ABI_FIELD(frac_params, rho_hat_initial),
    ABI_FIELD(frac_params, rho_hat_max),
    ABI_FIELD(frac_params, s_max),
    ABI_FIELD(frac_params, force_limit),
    ABI_FIELD(frac_params, k0),
    ABI_FIELD(frac_params, c0),
    ABI_FIELD(frac_params, c0_hi),
    ABI_FIELD(frac_params, m0),
    ABI_FIELD(frac_params, eps_p),
    ABI_FIELD(frac_params, fam_lambda),
    ABI_FIELD(frac_params, fam_kd),
    ABI_SIZE(frac_corner_input),
    ABI_FIELD(frac_corner_input, delta),
    ABI_FIELD(frac_corner_input, delta_dot),
    ABI_FIELD(frac_corner_input, velocity),
    ABI_SIZE(frac_corner_output),
    ABI_FIELD(frac_corner_output, force),
    ABI_FIELD(frac_corner_output, force_raw),
    ABI_FIELD(frac_corner_output, saturated),
    ABI_SIZE(frac_corner),
    ABI_FIELD(frac_corner, q),
    ABI_FIELD(frac_corner, r),
    ABI_FIELD(frac_corner, rho_hat),
    ABI_FIELD(frac_corner, s_int),
    ABI_FIELD(frac_corner, b),
    ABI_FIELD(frac_corner, status),
    ABI_FIELD(frac_corner, sigma),
    ABI_FIELD(frac_corner, lambda),
    ABI_FIELD(frac_corner, kd),
    ABI_FIELD(frac_corner, rho_d),
    ABI_FIELD(frac_corner, force_unsat),
    ABI_FIELD(frac_corner, z),
    ABI_FIELD(frac_corner, x_tilde),
    ABI_FIELD(frac_corner, x_tilde_dot),
    ABI_FIELD(frac_corner, xr_ddot),
    ABI_FIELD(frac_corner, force),
    ABI_FIELD(frac_corner, saturated),
    ABI_FIELD(frac_corner, index),
    ABI_SIZE(frac_controller),
    ABI_FIELD(frac_controller, params),
    ABI_FIELD(frac_controller, corner),
    ABI_FIELD(frac_controller, status),
    ABI_FIELD(frac_controller, mode),
    ABI_SIZE(frac_output_state),
    ABI_FIELD(frac_output_state, force),
    ABI_FIELD(frac_output_state, ramping),
    ABI_FIELD(frac_output_state, limit),
};

#define ABI_COUNT ((uint32_t)(sizeof k_abi / sizeof k_abi[0]))

uint32_t frac_abi_version(void)
{
    return FRAC_LAW_ABI_VERSION;
}

uint32_t frac_abi_count(void)
{
    return ABI_COUNT;
}

const char *frac_abi_name(uint32_t index)
{
    return (index < ABI_COUNT) ? k_abi[index].name : NULL;
}

int64_t frac_abi_value(uint32_t index)
{
    return (index < ABI_COUNT) ? k_abi[index].value : -1;
}

/* ------------------------------------------------------------------------ */
/* Batches                                                                   */
/* ------------------------------------------------------------------------ */

frac_status_t frac_sil_init_batch(frac_controller *ctrls, size_t n, const frac_params *params)
{
    size_t k;
    frac_status_t st = FRAC_STATUS_OK;
    for (k = 0u; k < n; k++) {
        st |= frac_controller_init(&ctrls[k], params);
    }
    return st;
}

frac_status_t frac_sil_set_mode_batch(frac_controller *ctrls, size_t n, uint8_t mode)
{
    size_t k;
    frac_status_t st = FRAC_STATUS_OK;
    for (k = 0u; k < n; k++) {
        st |= frac_controller_set_mode(&ctrls[k], mode);
    }
    return st;
}

void frac_sil_reset_batch(frac_controller *ctrls, size_t n)
{
    size_t k;
    for (k = 0u; k < n; k++) {
        frac_controller_reset(&ctrls[k]);
    }
}

void frac_sil_reset_adaptation_batch(frac_controller *ctrls, size_t n)
{
    size_t k;
    for (k = 0u; k < n; k++) {
        frac_controller_reset_adaptation(&ctrls[k]);
    }
}

frac_status_t frac_sil_step_batch(frac_controller *ctrls, size_t n, const int16_t *raw, int16_t *force_raw)
{
    size_t k;
    uint32_t i;
    frac_status_t st = FRAC_STATUS_OK;
    frac_corner_input in[FRAC_N_CORNERS];
    frac_corner_output out[FRAC_N_CORNERS];

    for (k = 0u; k < n; k++) {
        const int16_t *car = &raw[k * FRAC_N_CORNERS * 3u];
        for (i = 0u; i < FRAC_N_CORNERS; i++) {
            in[i] = frac_input_from_raw(car[3u * i], car[(3u * i) + 1u], car[(3u * i) + 2u]);
        }
        frac_controller_step(&ctrls[k], in, out);
        for (i = 0u; i < FRAC_N_CORNERS; i++) {
            force_raw[(k * FRAC_N_CORNERS) + i] = out[i].force_raw;
        }
        st |= frac_controller_status(&ctrls[k]);
    }
    return st;
}

void frac_sil_inputs_from_raw(const int16_t *raw, size_t n_corners, int32_t *inputs)
{
    size_t k;
    for (k = 0u; k < n_corners; k++) {
        const frac_corner_input in = frac_input_from_raw(raw[3u * k], raw[(3u * k) + 1u], raw[(3u * k) + 2u]);
        inputs[3u * k] = in.delta;
        inputs[(3u * k) + 1u] = in.delta_dot;
        inputs[(3u * k) + 2u] = in.velocity;
    }
}

void frac_sil_fam_batch(const frac_params *params, const int32_t *z, size_t n, int32_t *lambda, int32_t *kd)
{
    size_t k;
    for (k = 0u; k < n; k++) {
        lambda[k] = frac_fam_lookup(params->fam_lambda, z[k]);
        kd[k] = frac_fam_lookup(params->fam_kd, z[k]);
    }
}

void frac_sil_schedule_batch(const int32_t *x_tilde, const int32_t *x_tilde_dot, size_t n, int32_t sf1, int32_t *z)
{
    size_t k;
    for (k = 0u; k < n; k++) {
        z[k] = frac_schedule_input(x_tilde[k], x_tilde_dot[k], sf1);
    }
}

frac_status_t frac_sil_params_check(const frac_params *params)
{
    return frac_params_check(params);
}

void frac_sil_output_init_batch(frac_output_state *states, size_t n_corners)
{
    size_t k;
    for (k = 0u; k < n_corners; k++) {
        frac_output_init(&states[k]);
    }
}

void frac_sil_output_ramp_batch(frac_output_state *states, size_t n_corners)
{
    size_t k;
    for (k = 0u; k < n_corners; k++) {
        frac_output_ramp(&states[k]);
    }
}

void frac_sil_output_step_batch(frac_output_state *states, size_t n_corners, const int16_t *target, int16_t *force_raw)
{
    size_t k;
    for (k = 0u; k < n_corners; k++) {
        force_raw[k] = frac_output_step(&states[k], target[k]);
    }
}
