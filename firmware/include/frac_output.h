/**
 * @file frac_output.h
 * @brief The output stage between the law and the actuator frame: a slew-rate limit on every
 *        commanded force, and ramps (to 0 N on a fault or a mode change, back up on recovery).
 *
 * One frac_output_state per corner. Each control step frac_output_step() moves the commanded
 * force from its previous value towards the step's target (the law's force, or 0 N for a corner
 * that is not controlled) by at most
 *
 *   FRAC_OUTPUT_SLEW_N per step in normal operation (a safety net: the law on the roads of the
 *                      test suite changes its force by at most 281 N per step, docs/ecu.md), or
 *   FRAC_OUTPUT_RAMP_N per step while a ramp is running (frac_output_ramp(): after a fault, a
 *                      recovery, a mode change or an adaptation reset): 4000 N reach 0 N in 20
 *                      steps = 20 ms at 1 kHz. A ramp ends at the step where the force meets
 *                      its target; from then on the slew limit applies.
 *
 * Integer newtons (the ActuatorCmd raw unit), exact, no rounding; the result is always within
 * +-FRAC_FORCE_RAW_MAX (the target is clamped first). The same code runs in the ECU application
 * (frac_app.c) and in the SIL controller frac-fixed (firmware/ports/sil/frac_sil_law.c), so that
 * a simulation with tester commands commands the same forces as the ECU. No state outside the
 * caller's struct.
 */
#ifndef FRAC_OUTPUT_H
#define FRAC_OUTPUT_H

#include <stdint.h>

#include "frac_law.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest change of a commanded force in one control step in normal operation, N. */
#define FRAC_OUTPUT_SLEW_N 1000
/** Change per control step while a ramp runs, N: FRAC_FORCE_RAW_MAX to 0 N in FRAC_OUTPUT_RAMP_STEPS steps. */
#define FRAC_OUTPUT_RAMP_N 200
/** Longest ramp from full force to 0 N, control steps (20 ms at 1 kHz). */
#define FRAC_OUTPUT_RAMP_STEPS ((FRAC_FORCE_RAW_MAX + FRAC_OUTPUT_RAMP_N - 1) / FRAC_OUTPUT_RAMP_N)
FRAC_STATIC_ASSERT(FRAC_OUTPUT_RAMP_N > 0 && FRAC_OUTPUT_RAMP_N <= FRAC_OUTPUT_SLEW_N, ramp_slower_than_slew);

/** What limited the last step (frac_output_state.limit). */
enum {
    FRAC_OUTPUT_FREE = 0,    /**< the force reached its target */
    FRAC_OUTPUT_SLEWED = 1,  /**< the slew limit acted (normal operation) */
    FRAC_OUTPUT_RAMPING = 2  /**< a ramp was running at the step (it may have ended at it) */
};

/** The output stage of one corner. */
typedef struct {
    int16_t force;   /**< last commanded force, N, within +-FRAC_FORCE_RAW_MAX */
    uint8_t ramping; /**< 1 while a ramp runs */
    uint8_t limit;   /**< FRAC_OUTPUT_* of the last step */
} frac_output_state;

/** frac_output_init — force 0 N and a ramp running, so that the first controlled steps ramp up. */
void frac_output_init(frac_output_state *s);

/** frac_output_ramp — start a ramp (it runs until the force meets its target). */
void frac_output_ramp(frac_output_state *s);

/**
 * frac_output_step — one control step towards `target` (N, clamped to +-FRAC_FORCE_RAW_MAX):
 * the new force, moved by at most FRAC_OUTPUT_RAMP_N (ramp running) or FRAC_OUTPUT_SLEW_N.
 */
int16_t frac_output_step(frac_output_state *s, int16_t target);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_OUTPUT_H */
