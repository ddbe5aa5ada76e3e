/**
 * @file frac_fixed.c
 * @brief Out-of-line fixed-point helpers: divide, square root, exponential.
 *
 * Integer arithmetic only; contracts are documented in frac_fixed.h and
 * measured in tests/c/test_fixed.c (docs/fixed-point.md lists the figures).
 */
#include "frac_fixed.h"

/* ------------------------------------------------------------------------ */
/* Divide                                                                    */
/* ------------------------------------------------------------------------ */

/*
 * Signed, rounded (half up), saturated quotient from magnitudes.
 * n = |numerator|, d = |denominator| > 0, negative = sign of the exact quotient.
 *
 * With q = floor(n/d), r = n mod d (0 <= r < d) the exact magnitude is q + r/d.
 * Round half up of a positive value:  q + (r/d >= 1/2)  <=>  q + (r >= d - r).
 * Round half up of a negative value -(q + r/d) is -(q + (r/d > 1/2)), i.e. the
 * magnitude grows only when strictly above the tie: q + (r > d - r).
 * d - r > 0 so neither comparison can overflow; q + 1 cannot overflow because
 * d >= 2 whenever the increment happens (d == 1 gives r == 0).
 */
static int32_t frac_div_mag_rnd_sat(uint64_t n, uint64_t d, int negative, frac_status_t *status)
{
    uint64_t q = n / d;
    const uint64_t r = n % d;
    const uint64_t rest = d - r;

    if (negative != 0) {
        if (r > rest) {
            q += 1u;
        }
        if (q > ((uint64_t)INT32_MAX + 1u)) {
            frac_status_raise(status, FRAC_STATUS_SATURATED);
            return INT32_MIN;
        }
        if (q == ((uint64_t)INT32_MAX + 1u)) {
            return INT32_MIN;
        }
        return -(int32_t)q;
    }
    if (r >= rest) {
        q += 1u;
    }
    if (q > (uint64_t)INT32_MAX) {
        frac_status_raise(status, FRAC_STATUS_SATURATED);
        return INT32_MAX;
    }
    return (int32_t)q;
}

/* Result of a division by zero: the bound with the sign of the dividend. */
static int32_t frac_div_by_zero(int sign_of_num, frac_status_t *status)
{
    frac_status_raise(status, FRAC_STATUS_DIV_BY_ZERO);
    if (sign_of_num > 0) {
        return INT32_MAX;
    }
    if (sign_of_num < 0) {
        return INT32_MIN;
    }
    return 0;
}

int32_t frac_div_rnd_sat(int32_t a, int32_t b, uint32_t shift, frac_status_t *status)
{
    uint64_t n;

    if (shift > FRAC_DIV_MAX_SHIFT) {
        frac_status_raise(status, FRAC_STATUS_DOMAIN);
        return 0;
    }
    if (b == 0) {
        return frac_div_by_zero((a > 0) - (a < 0), status);
    }
    /* |a| <= 2^31 and shift <= 32: |a| * 2^shift <= 2^63 fits in uint64_t. */
    n = (uint64_t)frac_mag_u32(a) << shift;
    return frac_div_mag_rnd_sat(n, frac_mag_u32(b), (a < 0) != (b < 0), status);
}

int32_t frac_div_i64_rnd_sat(int64_t num, int64_t den, frac_status_t *status)
{
    if (den == 0) {
        return frac_div_by_zero((num > 0) - (num < 0), status);
    }
    return frac_div_mag_rnd_sat(frac_mag_u64(num), frac_mag_u64(den), (num < 0) != (den < 0), status);
}

/* ------------------------------------------------------------------------ */
/* Square root                                                               */
/* ------------------------------------------------------------------------ */

/*
 * Digit-by-digit (binary restoring) square root: returns floor(sqrt(x)) and
 * stores the remainder x - floor(sqrt(x))^2.
 * Before the step with bit = 4^j, R is the root formed from the result bits
 * above j, root = R * 4^(j+1) and rem = x - (R * 2^(j+1))^2. Setting result bit
 * j costs (R * 2^(j+1) + 2^j)^2 - (R * 2^(j+1))^2 = R * 4^(j+1) + 4^j
 * = root + bit; the bit is 1 when rem covers it. Then root/2 + bit (bit set) or
 * root/2 (bit clear) is the next R * 4^j. Bounds: R * 2^(j+1) <= sqrt(x) < 2^32,
 * so root < 2^(33+j) and root + bit < 2^64 for every j <= 30 (root = 0 at j = 31).
 */
static uint32_t frac_isqrt_rem_u64(uint64_t x, uint64_t *rem_out)
{
    uint64_t rem = x;
    uint64_t root = 0u;
    uint64_t bit = (uint64_t)1u << 62;

    while (bit > rem) {
        bit >>= 2;
    }
    while (bit != 0u) {
        const uint64_t trial = root + bit;
        if (rem >= trial) {
            rem -= trial;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    *rem_out = rem;
    return (uint32_t)root;
}

uint32_t frac_isqrt_u64(uint64_t x)
{
    uint64_t rem;
    return frac_isqrt_rem_u64(x, &rem);
}

int32_t frac_sqrt_rnd_sat_u64(uint64_t x, frac_status_t *status)
{
    uint64_t rem;
    uint64_t r = frac_isqrt_rem_u64(x, &rem);

    /*
     * sqrt(x) >= r + 1/2  <=>  x >= r^2 + r + 1/4  <=>  x - r^2 > r (integers).
     * rem = x - r^2 <= 2r, so the comparison is exact and ties cannot occur.
     */
    if (rem > r) {
        r += 1u;
    }
    if (r > (uint64_t)INT32_MAX) {
        frac_status_raise(status, FRAC_STATUS_SATURATED);
        return INT32_MAX;
    }
    return (int32_t)r;
}

int32_t frac_sqrt_rnd_sat(int32_t x, uint32_t frac_bits, frac_status_t *status)
{
    if ((x < 0) || (frac_bits > FRAC_DIV_MAX_SHIFT)) {
        frac_status_raise(status, FRAC_STATUS_DOMAIN);
        return 0;
    }
    /* x < 2^31, frac_bits <= 32: x * 2^frac_bits < 2^63. */
    return frac_sqrt_rnd_sat_u64((uint64_t)x << frac_bits, status);
}

/* ------------------------------------------------------------------------ */
/* Exponential of a non-positive Q16.16 argument                              */
/* ------------------------------------------------------------------------ */

/* ln 2 in Q8.56 (round(ln2 * 2^56), error 2^-57); k * ln2 for k <= 31 stays
 * below 2^61 and is off by at most 31 * 2^-57 < 2^-52. */
#define FRAC_EXP_LN2_Q56 UINT64_C(49946518145322874)
/* ln 2 in Q16.16 rounded down (45426.09...): only for the first guess of k. */
#define FRAC_EXP_LN2_Q16_FLOOR 45426u
/* |x| >= 22 (Q16.16): e^-22 = 2.8e-10 < 2^-31, the result rounds to 0. */
#define FRAC_EXP_UNDERFLOW_Q16 ((uint32_t)22u << 16)
/* Degree of the Taylor polynomial of e^-r on [0, ln2): the first omitted
 * term ln2^14 / 14! = 6.8e-14 is 7e-5 LSB of Q2.30. */
#define FRAC_EXP_DEGREE 13u

/* round(2^62 / n!) for n = 0..13, Q2.62 (generated with exact integer
 * arithmetic: (2^63 + n!) div (2 n!)). */
static const uint64_t k_exp_taylor_q62[FRAC_EXP_DEGREE + 1u] = {
    UINT64_C(4611686018427387904), /* 1/0!  */
    UINT64_C(4611686018427387904), /* 1/1!  */
    UINT64_C(2305843009213693952), /* 1/2!  */
    UINT64_C(768614336404564651),  /* 1/3!  */
    UINT64_C(192153584101141163),  /* 1/4!  */
    UINT64_C(38430716820228233),   /* 1/5!  */
    UINT64_C(6405119470038039),    /* 1/6!  */
    UINT64_C(915017067148291),     /* 1/7!  */
    UINT64_C(114377133393536),     /* 1/8!  */
    UINT64_C(12708570377060),      /* 1/9!  */
    UINT64_C(1270857037706),       /* 1/10! */
    UINT64_C(115532457973),        /* 1/11! */
    UINT64_C(9627704831),          /* 1/12! */
    UINT64_C(740592679),           /* 1/13! */
};

/*
 * p * r / 2^32 rounded half up, p in Q2.62 with p <= 2^62, r in Q0.32.
 * Two 32x32->64 products (UMULL on Cortex-M): the high part is at most
 * 2^30 * 2^32 = 2^62 and the low part is below 2^64, so nothing overflows.
 */
static uint64_t frac_mul_q62_q32_rnd(uint64_t p, uint32_t r)
{
    const uint64_t hi = (p >> 32) * (uint64_t)r;
    const uint64_t lo = (p & UINT64_C(0xFFFFFFFF)) * (uint64_t)r;
    return hi + (lo >> 32) + ((lo >> 31) & 1u);
}

frac_q30_t frac_exp_neg_q16(frac_q16_t x, frac_status_t *status)
{
    uint32_t a;         /* -x, Q16.16, 0 <= a < 22 * 2^16 after the checks */
    uint32_t k;         /* e^x = 2^-k * e^-r */
    uint64_t a_q56;
    uint64_t k_ln2_q56;
    uint64_t r_q56;     /* r = a - k ln2 in [0, ln2), Q8.56 */
    uint32_t r_q32;     /* r in Q0.32, truncated */
    uint64_t d_q56;     /* r - r_q32 * 2^-32, Q8.56, in [0, 2^24) */
    uint64_t p;         /* Horner accumulator, Q2.62 */
    uint32_t n;
    uint32_t shift;

    if (x > 0) {
        frac_status_raise(status, FRAC_STATUS_DOMAIN);
        return FRAC_Q30_ONE;
    }
    a = frac_mag_u32(x);
    if (a >= FRAC_EXP_UNDERFLOW_Q16) {
        return 0;
    }

    /* Range reduction. a / 45426 >= a / (ln2 * 2^16), and exceeds the true
     * floor by at most 1 for a < 22 * 2^16: one correction step suffices. */
    k = a / FRAC_EXP_LN2_Q16_FLOOR;
    a_q56 = (uint64_t)a << 40;                   /* < 2^61 */
    k_ln2_q56 = (uint64_t)k * FRAC_EXP_LN2_Q56;
    if (k_ln2_q56 > a_q56) {
        k -= 1u;
        k_ln2_q56 -= FRAC_EXP_LN2_Q56;
    }
    r_q56 = a_q56 - k_ln2_q56;
    /* r = r_q32 * 2^-32 + d * 2^-56: the polynomial takes the Q0.32 part
     * (r < ln2, so r_q32 < 2^32), the rest d in [0, 2^24) is applied below. */
    r_q32 = (uint32_t)(r_q56 >> 24);
    d_q56 = r_q56 & UINT64_C(0xFFFFFF);

    /* e^-r = c0 - r (c1 - r (c2 - ...)). Each partial sum stays positive and
     * <= its leading coefficient because r < 1 <= n + 1. */
    p = k_exp_taylor_q62[FRAC_EXP_DEGREE];
    for (n = FRAC_EXP_DEGREE; n > 0u; n--) {
        p = k_exp_taylor_q62[n - 1u] - frac_mul_q62_q32_rnd(p, r_q32);
    }
    /* e^-(r32 + d) = e^-r32 (1 - d + d^2/2 ...); d < 2^-32 so d^2/2 < 2^-65 is
     * below the Q2.62 resolution. (p >> 32) <= 2^30 and d < 2^24: the product
     * is below 2^54; shifted by 24 it is p * d in Q2.62 (truncated, < 2^-61). */
    p -= ((p >> 32) * d_q56) >> 24;

    /* Q2.62 * 2^-k -> Q2.30: one rounding (half up). k <= 31, shift <= 63. */
    shift = 32u + k;
    return (frac_q30_t)((p >> shift) + ((p >> (shift - 1u)) & 1u));
}
