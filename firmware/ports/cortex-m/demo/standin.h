/*
 * standin.h - tiny fixed-point stand-in used to exercise the test harness
 * until the real library (firmware/src) is built into the image.
 * Integer only: Q15 multiply-accumulate, 32x32->64 multiply, Q16.16 multiply
 * and divide with round-to-nearest and saturation.
 */
#ifndef FRAC_STANDIN_H
#define FRAC_STANDIN_H

#include <stdint.h>

/* sum(a[i]*b[i]) in Q30, rounded to Q15 and saturated to int32. */
int32_t standin_mac_q15(const int16_t *a, const int16_t *b, uint32_t n);

/* Full 64-bit product. */
int64_t standin_mul64(int32_t a, int32_t b);

/* Q16.16 * Q16.16 -> Q16.16, round half up, saturated. */
int32_t standin_mul_q16(int32_t a, int32_t b);

/* Q16.16 / Q16.16 -> Q16.16, truncating toward zero, saturated;
 * b == 0 gives +-INT32_MAX (0 for 0/0). */
int32_t standin_div_q16(int32_t a, int32_t b);

#endif /* FRAC_STANDIN_H */
