/**
 * @file frac_fixed.c
 * @brief Out-of-line fixed-point helpers: divide, square root, exponential
 *        (the exact test references of frac_fixed.h).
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
/* Exponential e^-x of a non-negative Q16.16 argument (test reference)        */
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

frac_q30_t frac_exp_neg_rnd(frac_q16_t x, frac_status_t *status)
{
    uint32_t a;         /* x, Q16.16, 0 <= a < 22 * 2^16 after the checks */
    uint32_t k;         /* e^-x = 2^-k * e^-r */
    uint64_t a_q56;
    uint64_t k_ln2_q56;
    uint64_t r_q56;     /* r = a - k ln2 in [0, ln2), Q8.56 */
    uint32_t r_q32;     /* r in Q0.32, truncated */
    uint64_t d_q56;     /* r - r_q32 * 2^-32, Q8.56, in [0, 2^24) */
    uint64_t p;         /* Horner accumulator, Q2.62 */
    uint32_t n;
    uint32_t shift;

    if (x < 0) {
        frac_status_raise(status, FRAC_STATUS_DOMAIN);
        return FRAC_Q30_ONE;
    }
    a = (uint32_t)x;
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

/* ======================================================================== */
/* The _fast variants: the law's hot path (contracts in frac_fixed.h)        */
/* ======================================================================== */

/* ------------------------------------------------------------------------ */
/* Division with 32-bit divides only                                         */
/* ------------------------------------------------------------------------ */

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
 * towards zero, i.e. up). Contract: frac_fixed.h.
 */
uint32_t frac_ratio_q30_fast(uint64_t num, uint64_t den, int negative)
{
    uint32_t d32;
    uint32_t n32;
    uint32_t q;   /* floor(n32 * 2^32 / d32): the ratio in Q0.32 */
    uint32_t rem;
    uint32_t mag; /* ratio in Q2.30, rounded half up */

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
        const uint32_t s = 32u - frac_clz32((uint32_t)(den >> 32));
        d32 = (uint32_t)(den >> s);
        n32 = (uint32_t)(num >> s);
    } else {
        const uint32_t lz = frac_clz32((uint32_t)den);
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

/* ------------------------------------------------------------------------ */
/* Fast 3-norm (multiply-only Newton on 1/sqrt)                              */
/* ------------------------------------------------------------------------ */

/*
 * Seeds of 1/sqrt(a) for a = x / 2^32 in [1/4, 1), indexed by the top 7 bits
 * of x (i = x >> 25 in 32..127): round(2^15 / sqrt((i + 1/2) / 128)), Q1.15.
 * Relative error of a seed over its interval <= 0.78 % (i = 32). A wrong entry
 * would show in the 1e6-case accuracy test of tests/c/test_law.c (two Newton
 * steps from a 5 % seed leave 2e-5, far above its 2^-25 bound).
 */
static const uint16_t k_rsqrt_seed_q15[96] = {
    65030u, 64052u, 63117u, 62222u, 61363u, 60540u, 59748u, 58987u,
    58254u, 57548u, 56867u, 56210u, 55574u, 54960u, 54366u, 53791u,
    53233u, 52693u, 52169u, 51660u, 51165u, 50685u, 50218u, 49763u,
    49321u, 48890u, 48470u, 48061u, 47663u, 47273u, 46894u, 46523u,
    46161u, 45807u, 45462u, 45124u, 44793u, 44470u, 44153u, 43843u,
    43540u, 43243u, 42951u, 42666u, 42386u, 42112u, 41843u, 41579u,
    41320u, 41065u, 40816u, 40571u, 40330u, 40093u, 39861u, 39632u,
    39408u, 39187u, 38970u, 38756u, 38546u, 38340u, 38136u, 37936u,
    37739u, 37545u, 37354u, 37166u, 36980u, 36798u, 36618u, 36441u,
    36266u, 36093u, 35924u, 35756u, 35591u, 35428u, 35267u, 35109u,
    34953u, 34798u, 34646u, 34496u, 34347u, 34201u, 34056u, 33913u,
    33772u, 33633u, 33496u, 33360u, 33225u, 33093u, 32962u, 32832u,
};

/* One Newton step y <- y (3 - a y^2) / 2 towards 1/sqrt(a); a Q0.32, y Q2.30 (uint32). */
FRAC_ALWAYS_INLINE uint32_t rsqrt_newton_step(uint32_t a, uint32_t y)
{
    const uint32_t y2 = (uint32_t)(frac_umul_wide_fast(y, y) >> 32);  /* y^2 <= 4, Q4.28 */
    const uint32_t h = (uint32_t)(frac_umul_wide_fast(a, y2) >> 30);  /* a y^2 ~ 1, Q2.30 (< 1.02) */
    const uint32_t c = (3u * (uint32_t)FRAC_Q30_ONE) - h;  /* 3 - a y^2 in (1.9, 2.1), Q2.30 */
    return (uint32_t)(frac_umul_wide_fast(y, c) >> 31);               /* y c / 2, Q2.30 */
}

int32_t frac_norm3_fast(int32_t a, int32_t b, int32_t c, frac_status_t *status)
{
    /* exact sum of squares, 2F fraction bits, <= 3 * 2^62 < 2^64 */
    const uint64_t x = frac_umul_wide_fast(frac_mag_u32(a), frac_mag_u32(a)) + frac_umul_wide_fast(frac_mag_u32(b), frac_mag_u32(b)) +
                       frac_umul_wide_fast(frac_mag_u32(c), frac_mag_u32(c));
    uint32_t k;   /* half of the normalising shift */
    uint32_t top; /* top 32 bits of x * 4^k: a in [1/4, 1), Q0.32 */
    uint32_t y;   /* ~ 1/sqrt(a), Q2.30 */
    uint64_t s;   /* ~ sqrt(a), Q0.32: then sqrt(x) ~ s / 2^k */

    if (x == 0u) {
        return 0;
    }
    k = frac_clz64(x) >> 1;
    top = (uint32_t)((x << (2u * k)) >> 32); /* x * 4^k in [2^62, 2^64) */
    y = (uint32_t)k_rsqrt_seed_q15[(top >> 25) - 32u] << 15;
    y = rsqrt_newton_step(top, y); /* error <= 1.5 e0^2 = 9.1e-5 */
    y = rsqrt_newton_step(top, y); /* error <= 1.3e-8 (+ truncation, 2^-29) */
    s = frac_umul_wide_fast(top, y) >> 30;
    if (s > UINT32_MAX) {
        s = UINT32_MAX;
    }
    /* sqrt(x) = sqrt(x 4^k) / 2^k = 2^32 sqrt(top / 2^32) / 2^k ~ s / 2^k; round half up. */
    if (k > 0u) {
        s = (s >> k) + ((s >> (k - 1u)) & 1u);
    }
    if (s > (uint64_t)INT32_MAX) {
        frac_status_raise(status, FRAC_STATUS_SATURATED);
        return INT32_MAX;
    }
    return (int32_t)s;
}

/* ------------------------------------------------------------------------ */
/* Fast exp(-x) (two tables and a cubic)                                     */
/* ------------------------------------------------------------------------ */

/* round(e^-i 2^31), i = 0..21, unsigned Q1.31 (e^0 = 2^31 exactly). */
static const uint32_t k_exp_int_q31[22] = {
    2147483648u, 790015084u, 290630308u, 106916915u, 39332535u, 14469631u,
    5323080u, 1958252u, 720401u, 265021u, 97496u, 35867u,
    13195u, 4854u, 1786u, 657u, 242u, 89u,
    33u, 12u, 4u, 2u,
};

/* round(e^-(j/64) 2^31), j = 0..63, unsigned Q1.31. */
static const uint32_t k_exp_frac_q31[64] = {
    2147483648u, 2114190000u, 2081412522u, 2049143212u, 2017374191u, 1986097703u,
    1955306112u, 1924991901u, 1895147668u, 1865766126u, 1836840104u, 1808362538u,
    1780326475u, 1752725071u, 1725551588u, 1698799390u, 1672461947u, 1646532828u,
    1621005702u, 1595874338u, 1571132600u, 1546774447u, 1522793931u, 1499185200u,
    1475942488u, 1453060120u, 1430532511u, 1408354160u, 1386519653u, 1365023658u,
    1343860928u, 1323026295u, 1302514674u, 1282321055u, 1262440510u, 1242868184u,
    1223599299u, 1204629150u, 1185953106u, 1167566608u, 1149465165u, 1131644360u,
    1114099840u, 1096827323u, 1079822591u, 1063081494u, 1046599943u, 1030373915u,
    1014399448u, 998672642u, 983189658u, 967946715u, 952940092u, 938166125u,
    923621208u, 909301788u, 895204371u, 881325513u, 867661828u, 854209978u,
    840966680u, 827928700u, 815092855u, 802456012u,
};

int32_t frac_exp_neg_fast(int32_t x)
{
    uint32_t ux; /* x, Q16.16, 0 < x < 22 */
    uint32_t g;  /* x = i + j/64 + g/2^16, g < 2^10 */
    uint32_t t;  /* g^2 < 2^20 */
    uint32_t c;  /* g^3 / 2^13 < 2^17 */
    uint32_t pa; /* e^-(g/2^16), Q1.31 */
    uint64_t e;  /* Q1.31 */

    if (x <= 0) {
        return (int32_t)FRAC_Q30_ONE;
    }
    if (x >= ((int32_t)22 << 16)) {
        return 0; /* e^-22 < 2^-31: rounds to 0 in Q2.30 */
    }
    ux = (uint32_t)x;
    g = ux & 0x3FFu;
    t = g * g;
    c = (t * g) >> 13;
    /* e^-a = 1 - a + a^2/2 - a^3/6 + O(a^4/24 < 2.5e-9) for a = g/2^16 < 1/64, in Q1.31:
     * a = g 2^15, a^2/2 = g^2 / 4, a^3/6 = g^3 / (6 2^17) = c / 96 ~ c * 5461 / 2^19. */
    pa = 0x80000000u - (g << 15) + ((t + 2u) >> 2) - (((c * 5461u) + (1u << 18)) >> 19);
    e = (frac_umul_wide_fast(k_exp_int_q31[ux >> 16], k_exp_frac_q31[(ux >> 10) & 0x3Fu]) + (1u << 30)) >> 31; /* <= 2^31 */
    e = (frac_umul_wide_fast((uint32_t)e, pa) + (1u << 30)) >> 31;
    return (int32_t)((e + 1u) >> 1); /* Q1.31 -> Q2.30, half up */
}
