/**
 * @file frac_output.c
 * @brief Slew-rate limit and ramps of the commanded forces (see frac_output.h).
 */
#include "frac_output.h"

void frac_output_init(frac_output_state *s)
{
    s->force = 0;
    s->ramping = 1u;
    s->limit = FRAC_OUTPUT_FREE;
}

void frac_output_ramp(frac_output_state *s)
{
    s->ramping = 1u;
}

int16_t frac_output_step(frac_output_state *s, int16_t target)
{
    const int32_t step = (s->ramping != 0u) ? FRAC_OUTPUT_RAMP_N : FRAC_OUTPUT_SLEW_N;
    int32_t goal = target;
    int32_t delta;

    if (goal > FRAC_FORCE_RAW_MAX) {
        goal = FRAC_FORCE_RAW_MAX;
    } else if (goal < -FRAC_FORCE_RAW_MAX) {
        goal = -FRAC_FORCE_RAW_MAX;
    }
    delta = goal - (int32_t)s->force; /* |delta| <= 2 * FRAC_FORCE_RAW_MAX: no overflow */
    s->limit = (s->ramping != 0u) ? (uint8_t)FRAC_OUTPUT_RAMPING : (uint8_t)FRAC_OUTPUT_FREE;
    if (delta > step) {
        s->force = (int16_t)(s->force + step);
    } else if (delta < -step) {
        s->force = (int16_t)(s->force - step);
    } else {
        s->force = (int16_t)goal;
        s->ramping = 0u; /* target met: the ramp is over */
        return s->force;
    }
    if (s->ramping == 0u) {
        s->limit = FRAC_OUTPUT_SLEWED;
    }
    return s->force;
}
