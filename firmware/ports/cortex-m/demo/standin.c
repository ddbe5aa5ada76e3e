/* standin.c - see standin.h. */
#include "standin.h"

static int32_t sat_i64(int64_t v)
{
    if (v > INT32_MAX) {
        return INT32_MAX;
    }
    if (v < INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)v;
}

/* Arithmetic right shift defined for negative values too (no reliance on
 * implementation-defined >> of negative numbers). */
static int64_t asr64(int64_t v, unsigned s)
{
    if (v >= 0) {
        return (int64_t)((uint64_t)v >> s);
    }
    return -(int64_t)(((uint64_t)(-(v + 1)) >> s)) - 1;
}

int32_t standin_mac_q15(const int16_t *a, const int16_t *b, uint32_t n)
{
    int64_t acc = 0;
    uint32_t i;
    for (i = 0; i < n; ++i) {
        acc += (int32_t)a[i] * (int32_t)b[i];
    }
    return sat_i64(asr64(acc + (1 << 14), 15u));
}

int64_t standin_mul64(int32_t a, int32_t b)
{
    return (int64_t)a * (int64_t)b;
}

int32_t standin_mul_q16(int32_t a, int32_t b)
{
    int64_t p = (int64_t)a * (int64_t)b;
    return sat_i64(asr64(p + (1 << 15), 16u));
}

int32_t standin_div_q16(int32_t a, int32_t b)
{
    if (b == 0) {
        return a > 0 ? INT32_MAX : (a < 0 ? -INT32_MAX : 0);
    }
    return sat_i64(((int64_t)a * 65536) / (int64_t)b);
}
