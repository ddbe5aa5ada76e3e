/**
 * @file frac_fam.c
 * @brief Fuzzy gain schedule of the FRAC law: the saturated-division input z,
 *        the table lookup, and the one division per corner it needs.
 *
 * docs/control-law.md section 4; formats: docs/fixed-point.md "Signals".
 * Integer only. The divide uses 32-bit divisions only (no 64-bit division,
 * which Cortex-M would run in a library loop).
 */
#include "frac_law.h"
#include "frac_law_ops.h"

/* Fraction bits of u = z + 1 below the table index: 31 - FRAC_FAM_INDEX_BITS. */
#define FAM_FRAC_BITS (31u - FRAC_FAM_INDEX_BITS)
/* |x_tilde_dot| Q5.27 and SF1 * |x_tilde| (Q16.16 * Q4.28) compared with 44 fraction bits. */
#define SCHED_CMP_BITS (FRAC_F_N + FRAC_F_XT)

/* Number of leading zero bits of x != 0 (portable; gcc/clang use CLZ / __clzsi2). */
static uint32_t fam_clz32(uint32_t x)
{
#if defined(__GNUC__)
    return (uint32_t)__builtin_clz(x);
#else
    uint32_t n = 0u;
    if ((x >> 16) == 0u) {
        n += 16u;
        x <<= 16;
    }
    if ((x >> 24) == 0u) {
        n += 8u;
        x <<= 8;
    }
    if ((x >> 28) == 0u) {
        n += 4u;
        x <<= 4;
    }
    if ((x >> 30) == 0u) {
        n += 2u;
        x <<= 2;
    }
    if ((x >> 31) == 0u) {
        n += 1u;
    }
    return n;
#endif
}

uint32_t frac_divlu_q32(uint32_t u1, uint32_t d, uint32_t *rem)
{
    /*
     * Long division of the two-word dividend (u1 : 0) by the normalised d
     * (top bit set) in base 2^16: two quotient digits, each estimated from the
     * divisor's top digit dh and corrected at most twice (the estimate exceeds
     * the true digit by at most 2 for a normalised divisor). All products are
     * of a digit (< 2^16 after the first test) by a digit, so nothing
     * overflows; the partial remainders are computed modulo 2^32, which is
     * exact because their true values are below d < 2^32.
     */
    const uint32_t dh = d >> 16;
    const uint32_t dl = d & 0xFFFFu;
    uint32_t qh;
    uint32_t ql;
    uint32_t rhat;
    uint32_t mid; /* partial remainder after the high digit, < d */

    qh = u1 / dh;
    rhat = u1 - (qh * dh);
    while ((qh > 0xFFFFu) || ((qh * dl) > (rhat << 16))) {
        qh -= 1u;
        rhat += dh;
        if (rhat > 0xFFFFu) {
            break;
        }
    }
    mid = (u1 << 16) - (qh * d);

    ql = mid / dh;
    rhat = mid - (ql * dh);
    while ((ql > 0xFFFFu) || ((ql * dl) > (rhat << 16))) {
        ql -= 1u;
        rhat += dh;
        if (rhat > 0xFFFFu) {
            break;
        }
    }
    *rem = (mid << 16) - (ql * d);
    return (qh << 16) | ql;
}

/*
 * Magnitude of the signed, round-half-up quotient (+-num/den) * 2^30 for
 * 0 <= num <= den (negative != 0 for a negative result: exact ties then round
 * towards zero, i.e. up).
 */
static uint32_t fam_ratio_q30_signed(uint64_t num, uint64_t den, int negative)
{
    uint32_t d32;
    uint32_t n32;
    uint32_t q;   /* floor(n32 * 2^32 / d32): the ratio in Q0.32 */
    uint32_t rem;
    uint32_t mag; /* ratio in Q2.30, rounded half up */
    uint32_t lz;

    if (den == 0u) {
        return 0u;
    }
    if (num >= den) {
        return FRAC_Q30_ONE;
    }
    /* Normalise den to [2^31, 2^32): exact left shift, or truncating right
     * shift (relative error < 2^-31) when den >= 2^32. num < den keeps
     * n32 <= d32 either way. */
    if ((den >> 32) != 0u) {
        const uint32_t s = 32u - fam_clz32((uint32_t)(den >> 32));
        d32 = (uint32_t)(den >> s);
        n32 = (uint32_t)(num >> s);
    } else {
        lz = fam_clz32((uint32_t)den);
        d32 = (uint32_t)den << lz;
        n32 = (uint32_t)num << lz;
    }
    if (n32 >= d32) {
        return FRAC_Q30_ONE;
    }
    q = frac_divlu_q32(n32, d32, &rem);
    /* Q0.32 -> Q2.30: floor(x + 1/2) with x = q/4 + rem/(4 d32) is
     * floor((q + 2) / 4) (floor of a floor). For a negative result a tie
     * (x exactly k + 1/2: q mod 4 == 2 and rem == 0) rounds to the smaller
     * magnitude. q + 2 is formed in 64 bits. */
    mag = (uint32_t)(((uint64_t)q + 2u) >> 2);
    if ((negative != 0) && ((q & 3u) == 2u) && (rem == 0u)) {
        mag -= 1u;
    }
    return mag;
}

uint32_t frac_ratio_q30(uint64_t num, uint64_t den)
{
    return fam_ratio_q30_signed(num, den, 0);
}

int32_t frac_schedule_input(int32_t x_tilde, int32_t x_tilde_dot, int32_t sf1)
{
    /* |x_tilde_dot| (Q5.27 m/s) -> 44 fraction bits: < 2^31 * 2^17 = 2^48. */
    const uint64_t lhs = (uint64_t)frac_mag_u32(x_tilde_dot) << (SCHED_CMP_BITS - FRAC_F_RATE);
    /* SF1 |x_tilde|: Q16.16 * Q4.28 = 44 fraction bits, <= 2^62. */
    const uint64_t rhs = law_umul(frac_mag_u32(sf1), frac_mag_u32(x_tilde));
    /* -x_tilde_dot * x_tilde >= 0  <=>  the two do not have the same strict sign. */
    const int same_sign = ((x_tilde > 0) && (x_tilde_dot > 0)) || ((x_tilde < 0) && (x_tilde_dot < 0));
    uint32_t mag; /* |z|, Q2.30 */

    if (lhs >= rhs) {
        /* Outside the universe (includes x_tilde == 0 and 0/0): no division. */
        return (same_sign != 0) ? -(int32_t)FRAC_Q30_ONE : (int32_t)FRAC_Q30_ONE;
    }
    /* Here x_tilde != 0 and |z| < 1: z = -x_tilde_dot / (SF1 x_tilde), sign
     * negative when both have the same sign. */
    mag = fam_ratio_q30_signed(lhs, rhs, same_sign);
    return (same_sign != 0) ? -(int32_t)mag : (int32_t)mag;
}

/* One interval's interpolation: t[k] + round_half_up((t[k+1] - t[k]) f / 2^23); the
 * difference is formed in 64 bits and the result lies between t[k] and t[k+1]. */
static int32_t fam_interp(const int32_t *table, uint32_t k, uint32_t f)
{
    const int64_t diff = (int64_t)table[k + 1u] - (int64_t)table[k];
    /* f < 2^23; the difference fits int32 for non-negative tables (lambda, K_D), else the 64-bit product */
    const int64_t step = ((diff >= INT32_MIN) && (diff <= INT32_MAX)) ? law_mul((int32_t)diff, (int32_t)f)
                                                                       : diff * (int64_t)f;
    return (int32_t)((int64_t)table[k] + law_rnd64(step, FAM_FRAC_BITS)); /* |step| < 2^55 */
}

int32_t frac_fam_lookup2(const int32_t *table_a, const int32_t *table_b, int32_t z, int32_t *value_a)
{
    uint32_t u;
    if (z >= (int32_t)FRAC_Q30_ONE) {
        *value_a = table_a[FRAC_FAM_POINTS - 1u];
        return table_b[FRAC_FAM_POINTS - 1u];
    }
    if (z <= -(int32_t)FRAC_Q30_ONE) {
        *value_a = table_a[0];
        return table_b[0];
    }
    u = (uint32_t)(z + (int32_t)FRAC_Q30_ONE);
    *value_a = fam_interp(table_a, u >> FAM_FRAC_BITS, u & ((1u << FAM_FRAC_BITS) - 1u));
    return fam_interp(table_b, u >> FAM_FRAC_BITS, u & ((1u << FAM_FRAC_BITS) - 1u));
}

int32_t frac_fam_lookup(const int32_t *table, int32_t z)
{
    uint32_t u; /* z + 1, Q1.31 as uint32, in (0, 2^31) */

    if (z >= (int32_t)FRAC_Q30_ONE) {
        return table[FRAC_FAM_POINTS - 1u];
    }
    if (z <= -(int32_t)FRAC_Q30_ONE) {
        return table[0];
    }
    /* z in (-2^30, 2^30): z + 2^30 in (0, 2^31), Q2.30 of z + 1 = Q1.31 of (z + 1) / 2 */
    /* index k = u >> 23 (0 .. 255), position f = u mod 2^23 inside the interval */
    u = (uint32_t)(z + (int32_t)FRAC_Q30_ONE);
    return fam_interp(table, u >> FAM_FRAC_BITS, u & ((1u << FAM_FRAC_BITS) - 1u));
}
