/**
 * @file frac_test_util.h
 * @brief Test-only helpers: deterministic PRNG, double references, error stats.
 *
 * Tests may use double and libm (the library may not). Errors are measured in
 * LSB of the output format against a double reference computed here, and
 * reported with printf as "max error" and SNR in dB.
 */
#ifndef FRAC_TEST_UTIL_H
#define FRAC_TEST_UTIL_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>

/* ---- deterministic PRNG (SplitMix64) ------------------------------------ */

typedef struct {
    uint64_t state;
} test_rng_t;

static inline uint64_t test_rng_u64(test_rng_t *rng)
{
    uint64_t z;
    rng->state += UINT64_C(0x9E3779B97F4A7C15);
    z = rng->state;
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

static inline uint32_t test_rng_u32(test_rng_t *rng)
{
    return (uint32_t)(test_rng_u64(rng) >> 32);
}

/* Uniform bit pattern as int32_t (two's complement reinterpretation). */
static inline int32_t test_rng_i32(test_rng_t *rng)
{
    const uint32_t u = test_rng_u32(rng);
    return (u > (uint32_t)INT32_MAX) ? (int32_t)(-1 - (int32_t)(UINT32_MAX - u)) : (int32_t)u;
}

/*
 * int32_t with a log-uniform magnitude: 0..31 significant bits, random sign,
 * so every shift count sees both in-range and saturating results.
 */
static inline int32_t test_rng_i32_logmag(test_rng_t *rng)
{
    const uint64_t r = test_rng_u64(rng);
    const uint32_t bits = (uint32_t)(r % 33u); /* 0..32 */
    const uint32_t mag = (bits >= 32u) ? UINT32_MAX : (uint32_t)((r >> 8) & ((UINT64_C(1) << bits) - 1u));
    if ((r & 0x80u) != 0u) {
        /* negative: -mag, with mag up to 2^31 */
        if (mag >= UINT32_C(0x80000000)) {
            return INT32_MIN;
        }
        return -(int32_t)mag;
    }
    return (mag > (uint32_t)INT32_MAX) ? INT32_MAX : (int32_t)mag;
}

/* uint64_t with a log-uniform magnitude (0..64 significant bits). */
static inline uint64_t test_rng_u64_logmag(test_rng_t *rng)
{
    const uint32_t bits = test_rng_u32(rng) % 65u;
    const uint64_t v = test_rng_u64(rng);
    return (bits >= 64u) ? v : (v & ((UINT64_C(1) << bits) - 1u));
}

/* int64_t with a log-uniform magnitude (0..63 bits), random sign. */
static inline int64_t test_rng_i64_logmag(test_rng_t *rng)
{
    const uint64_t r = test_rng_u64(rng);
    const uint32_t c = test_rng_u32(rng);
    const uint32_t bits = c % 64u;
    const int64_t mag = (int64_t)(r & ((UINT64_C(1) << bits) - 1u));
    return ((c & 0x80000000u) != 0u) ? -mag : mag;
}

/* Operands every sweep also tries exhaustively in pairs. */
static const int32_t k_special_i32[] = {
    INT32_MIN, INT32_MIN + 1, -1073741824, -65537, -65536, -65535, -32768, -3, -2, -1,
    0, 1, 2, 3, 32767, 65535, 65536, 65537, 46340, 46341, 1073741824, INT32_MAX - 1, INT32_MAX,
};
#define TEST_N_SPECIAL (sizeof(k_special_i32) / sizeof(k_special_i32[0]))

/* ---- references ---------------------------------------------------------- */

/* Exact p as the sum of two exactly representable doubles, scaled by 2^-shift. */
static inline double test_i64_scaled(int64_t p, int shift)
{
    const uint32_t lo = (uint32_t)((uint64_t)p & UINT64_C(0xFFFFFFFF));
    const int64_t hi = (p - (int64_t)lo) / INT64_C(4294967296); /* exact */
    return ldexp((double)hi, 32 - shift) + ldexp((double)lo, -shift);
}

/* a * b / 2^shift in double; relative error <= 2^-53 (the product is exact). */
static inline double test_ref_mul(int32_t a, int32_t b, int shift)
{
    return test_i64_scaled((int64_t)a * (int64_t)b, shift);
}

/* ---- error statistics ---------------------------------------------------- */

typedef struct {
    double max_err;     /* LSB */
    double worst_ref;   /* reference value at max_err */
    double sum_sig2;
    double sum_err2;
    long n;
} test_err_stats_t;

static inline void test_stats_init(test_err_stats_t *s)
{
    s->max_err = 0.0;
    s->worst_ref = 0.0;
    s->sum_sig2 = 0.0;
    s->sum_err2 = 0.0;
    s->n = 0;
}

/* Returns |got - ref| (LSB) after accumulating it. */
static inline double test_stats_add(test_err_stats_t *s, double ref, double got)
{
    const double e = got - ref;
    const double ae = fabs(e);
    if (ae > s->max_err) {
        s->max_err = ae;
        s->worst_ref = ref;
    }
    s->sum_sig2 += ref * ref;
    s->sum_err2 += e * e;
    s->n++;
    return ae;
}

static inline double test_stats_snr_db(const test_err_stats_t *s)
{
    if (s->sum_err2 <= 0.0) {
        return HUGE_VAL; /* no error at all: infinite SNR */
    }
    return 10.0 * log10(s->sum_sig2 / s->sum_err2);
}

static inline void test_stats_report(const char *name, const test_err_stats_t *s)
{
    printf("[ MEASURE  ] %-34s n=%-9ld max_err=%.6f LSB  SNR=%.1f dB\n", name, s->n, s->max_err,
           test_stats_snr_db(s));
}

#endif /* FRAC_TEST_UTIL_H */
