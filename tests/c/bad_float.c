/*
 * Deliberate violation of the no-float rule: a library-style source that uses
 * float and double. It is valid, warning-clean C99 under the library's
 * warning flags, so only the no-float guards can reject it.
 *
 * Used by two ctests (never by a build target):
 *   nofloat_guard_rejects_double   compiling it with frac_core's flags must fail
 *   nofloat_scan_detects_float     the token scan must report exactly 3 lines
 * Words in comments such as float, double and 1.5 are not violations.
 */
#include <stdint.h>

#include "frac_fixed.h"

int32_t frac_bad_scale(int32_t x);

int32_t frac_bad_scale(int32_t x)
{
    const double gain = 1.5;
    const float offset = 2e1f;
    double y = (double)x * gain + (double)offset;
    return (int32_t)y;
}
