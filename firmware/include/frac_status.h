/**
 * @file frac_status.h
 * @brief Sticky status flags shared by every FRAC arithmetic helper.
 *
 * A caller owns one frac_status_t (per control step, per corner, ...) and passes
 * it by pointer to every helper that can leave its ideal result. Helpers only
 * ever OR bits into it; nothing in the library clears a bit. The caller reads
 * the word after a block of arithmetic and clears it itself when it has acted.
 *
 * Bits 0..7 are reserved for the arithmetic module (frac_fixed.h). Other
 * modules (law, codec, ports) define their flags from FRAC_STATUS_FIRST_FREE_BIT
 * upwards in their own headers.
 *
 * See docs/fixed-point.md, "Status flags".
 */
#ifndef FRAC_STATUS_H
#define FRAC_STATUS_H

#include <stdint.h>

/** Bit set of FRAC_STATUS_* flags. */
typedef uint32_t frac_status_t;

/** No flag set. */
#define FRAC_STATUS_OK ((frac_status_t)0u)

/**
 * A result left the range of its output format and was clamped to the nearest
 * bound (INT32_MIN/INT32_MAX, or the int64 bounds for *_i64 helpers).
 */
#define FRAC_STATUS_SATURATED ((frac_status_t)1u << 0)

/**
 * A division had a zero divisor. The result was the bound of the output format
 * with the sign of the dividend (0 for 0/0). FRAC_STATUS_SATURATED is NOT set
 * by a division by zero: the two flags are distinct.
 */
#define FRAC_STATUS_DIV_BY_ZERO ((frac_status_t)1u << 1)

/**
 * An argument was outside the documented domain of the helper (square root of
 * a negative value, exp of a positive argument, an unsupported shift count).
 * The helper still returned the documented, defined value.
 */
#define FRAC_STATUS_DOMAIN ((frac_status_t)1u << 2)

/** All flags of the arithmetic module. */
#define FRAC_STATUS_ARITH_MASK \
    (FRAC_STATUS_SATURATED | FRAC_STATUS_DIV_BY_ZERO | FRAC_STATUS_DOMAIN)

/** First bit other modules may use for their own flags. */
#define FRAC_STATUS_FIRST_FREE_BIT 8u

/**
 * frac_status_raise — OR flags into *status (sticky: never clears a bit).
 * status must not be NULL (true of every helper taking a frac_status_t *).
 */
static inline void frac_status_raise(frac_status_t *status, frac_status_t flags)
{
    *status |= flags;
}

#endif /* FRAC_STATUS_H */
