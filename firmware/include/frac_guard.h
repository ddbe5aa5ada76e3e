/**
 * @file frac_guard.h
 * Cheap run-time integrity checks of a frac_controller context: what a production ECU runs before each
 * control step so that a corrupted context (a RAM bit flip, a stray write) is noticed instead of acted on.
 *
 * frac_guard_seal() records, at init time, the params pointer the controller must use and a CRC-32 of
 * the params block; frac_guard_check() then compares, each step and before frac_controller_step():
 *
 *   FRAC_GUARD_PARAMS_POINTER  ctrl->params is not the sealed pointer (checked first: nothing is read
 *                              through a bad pointer)
 *   FRAC_GUARD_PARAMS_VERSION  params->version != FRAC_PARAMS_VERSION
 *   FRAC_GUARD_PARAMS_CRC      the params block no longer has its sealed CRC-32 (calibration corrupted)
 *   FRAC_GUARD_MODE            ctrl->mode is not one of FRAC_MODE_*
 *   FRAC_GUARD_STATE_RANGE     a state outside its invariant: rho_hat not in [0, rho_hat_max], S not in
 *                              [0, S_max], corner.index != its position (docs/fixed-point.md)
 *
 * A nonzero result means: do not step this context; put the outputs in their safe state (0 N, passive)
 * and re-initialise (tests/faults/inject_faults.py measures the effect, docs/evidence.md).
 * Cost: one pass over sizeof(frac_params) bytes (CRC-32, bitwise, no table) plus 4 x 4 compares.
 */
#ifndef FRAC_GUARD_H
#define FRAC_GUARD_H

#include <stdint.h>

#include "frac_law.h"

#define FRAC_GUARD_PARAMS_POINTER ((uint32_t)1u << 0)
#define FRAC_GUARD_PARAMS_VERSION ((uint32_t)1u << 1)
#define FRAC_GUARD_PARAMS_CRC ((uint32_t)1u << 2)
#define FRAC_GUARD_MODE ((uint32_t)1u << 3)
#define FRAC_GUARD_STATE_RANGE ((uint32_t)1u << 4)

/** What frac_guard_check() compares against; filled once by frac_guard_seal(). */
typedef struct frac_guard {
    const frac_params *params; /**< the params the controller was initialised with */
    uint32_t params_crc;       /**< CRC-32 (IEEE 802.3, reflected) of *params */
} frac_guard;

/** CRC-32 (poly 0x04C11DB7 reflected, init and final xor 0xFFFFFFFF) of len bytes. */
uint32_t frac_guard_crc32(const uint8_t *data, uint32_t len);

/** Record params (may be NULL: every check then reports FRAC_GUARD_PARAMS_POINTER). */
void frac_guard_seal(frac_guard *guard, const frac_params *params);

/** 0 when ctrl is consistent with the seal, else the FRAC_GUARD_* bits of every failed check. */
uint32_t frac_guard_check(const frac_guard *guard, const frac_controller *ctrl);

#endif /* FRAC_GUARD_H */
