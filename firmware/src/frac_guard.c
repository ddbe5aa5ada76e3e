/* frac_guard.c - run-time integrity checks of a controller context (frac_guard.h). */
#include "frac_guard.h"

#include <stddef.h>

uint32_t frac_guard_crc32(const uint8_t *data, uint32_t len)
{
    uint32_t crc = 0xFFFFFFFFu;
    uint32_t i;
    uint32_t bit;

    for (i = 0u; i < len; i++) {
        crc ^= (uint32_t)data[i];
        for (bit = 0u; bit < 8u; bit++) {
            const uint32_t lsb = crc & 1u;
            crc >>= 1;
            if (lsb != 0u) {
                crc ^= 0xEDB88320u;
            }
        }
    }
    return crc ^ 0xFFFFFFFFu;
}

static uint32_t params_crc(const frac_params *params)
{
    return frac_guard_crc32((const uint8_t *)params, (uint32_t)sizeof(*params));
}

void frac_guard_seal(frac_guard *guard, const frac_params *params)
{
    guard->params = params;
    guard->params_crc = (params != NULL) ? params_crc(params) : 0u;
}

static uint32_t check_states(const frac_controller *ctrl, const frac_params *p)
{
    uint32_t i;
    uint32_t bad = 0u;

    for (i = 0u; i < (uint32_t)FRAC_N_CORNERS; i++) {
        const frac_corner *c = &ctrl->corner[i];
        if ((c->rho_hat < 0) || (c->rho_hat > p->rho_hat_max) || (c->s_int < 0) || (c->s_int > p->s_max) ||
            ((uint32_t)c->index != i)) {
            bad = FRAC_GUARD_STATE_RANGE;
        }
    }
    return bad;
}

uint32_t frac_guard_check(const frac_guard *guard, const frac_controller *ctrl)
{
    uint32_t bad = 0u;
    const frac_params *p = ctrl->params;

    if ((p == NULL) || (p != guard->params)) {
        bad = FRAC_GUARD_PARAMS_POINTER;
    } else {
        if (p->version != FRAC_PARAMS_VERSION) {
            bad |= FRAC_GUARD_PARAMS_VERSION;
        }
        if (params_crc(p) != guard->params_crc) {
            bad |= FRAC_GUARD_PARAMS_CRC;
        }
        bad |= check_states(ctrl, p);
    }
    if ((ctrl->mode != FRAC_MODE_PASSIVE) && (ctrl->mode != FRAC_MODE_CONSTANT_GAINS) &&
        (ctrl->mode != FRAC_MODE_FUZZY)) {
        bad |= FRAC_GUARD_MODE;
    }
    return bad;
}
