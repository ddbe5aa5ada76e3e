/**
 * @file test_law.c
 * @brief cmocka tests of the fixed-point FRAC law (frac_law.h, frac_fam.c,
 *        frac_law.c) with the default calibration (frac_calibration.h).
 *
 * What must hold, with numbers: FAM lookup exact at nodes and between nodes,
 * clamped at the ends; the saturated-division rule of z; the one division
 * and the fast norm/exp against exact references; zero input -> 0 N and no
 * adaptation; passive mode; the +-4000 N clamp with its flag; three control
 * steps checked by hand and against the float reference; extreme raw inputs
 * for many steps -> bounded output, documented flags, states in range, no UB
 * (this file also runs under FRAC_SANITIZE=ON). Issue 11: every condition of frac_params_check at
 * its bound; rho_hat's projection at 0 and rho_hat_max, S's clamp at S_max, the leakage, the damping
 * split with f_c = 0 and > 0, and each in-law saturation a checked calibration can reach, with its
 * value and flag.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>

#include <cmocka.h>

#include "frac_calibration.h"
#include "frac_law.h"
#include "frac_paper_params.h"
#include "frac_test_util.h"
/* frac_fixed.h's _fast variants are tested against their exact siblings here
 * (and, in test_law_mul16, with the Cortex-M0+ multiply path FRAC_MUL16) */
#include "frac_fixed.h"

#define Q30 1073741824.0
#define Q16 65536.0

/* The paper's law (comfort.toml, generated into tests/vectors/frac_paper_params.c): the hand
 * calculations and Table 1 nodes below are its numbers. The default calibration is held by the
 * closed-loop vectors (tests/python, Cortex-M suites) and by the extreme-input test at the end. */
static const frac_params *P = &frac_paper_params;

static double q_to(int64_t v, int frac_bits)
{
    return ldexp((double)v, -frac_bits);
}

static void step_raw(frac_controller *c, const int16_t raw[4][3], frac_corner_output out[4])
{
    frac_corner_input in[4];
    uint32_t i;
    for (i = 0u; i < 4u; i++) {
        in[i] = frac_input_from_raw(raw[i][0], raw[i][1], raw[i][2]);
    }
    frac_controller_step(c, in, out);
}

static void init_mode(frac_controller *c, frac_mode_t mode)
{
    assert_int_equal(frac_controller_init(c, P), FRAC_STATUS_OK);
    assert_int_equal(frac_controller_set_mode(c, mode), FRAC_STATUS_OK);
}

/* ---- raw units ------------------------------------------------------------ */

static void test_input_from_raw_within_0p62_lsb_for_every_int16(void **state)
{
    double worst_d = 0.0;
    double worst_v = 0.0;
    int32_t raw;
    (void)state;
    for (raw = INT16_MIN; raw <= INT16_MAX; raw++) {
        const frac_corner_input in = frac_input_from_raw((int16_t)raw, (int16_t)raw, (int16_t)(-raw - 1));
        const double ed = fabs((double)in.delta - (double)raw * 5e-6 * ldexp(1.0, 31));
        const double ev = fabs((double)in.delta_dot - (double)raw * 1e-4 * ldexp(1.0, 27));
        const double ev2 = fabs((double)in.velocity - (double)(-raw - 1) * 1e-4 * ldexp(1.0, 27));
        worst_d = fmax(worst_d, ed);
        worst_v = fmax(worst_v, fmax(ev, ev2));
    }
    printf("input conversion: max error %.4f LSB (Q1.31 deflection), %.4f LSB (Q5.27 rate/velocity)\n", worst_d,
           worst_v);
    assert_true(worst_d <= 0.62);
    assert_true(worst_v <= 0.62);
    /* full scale stays inside the formats: 0.16384 m < 1, 3.2768 m/s < 16 */
    assert_int_equal(frac_input_from_raw(INT16_MIN, 0, 0).delta, -351843721); /* -0.16384 * 2^31, rounded */
}

static void test_force_to_raw_rounds_half_up_and_clamps(void **state)
{
    (void)state;
    assert_int_equal(frac_force_to_raw((int32_t)(2.5 * Q16)), 3);
    assert_int_equal(frac_force_to_raw((int32_t)(-2.5 * Q16)), -2);
    assert_int_equal(frac_force_to_raw((int32_t)(2.4999847 * Q16)), 2);
    assert_int_equal(frac_force_to_raw((int32_t)(-2.5000153 * Q16)), -3);
    assert_int_equal(frac_force_to_raw(4000 * 65536), 4000);
    assert_int_equal(frac_force_to_raw((int32_t)(4000.4 * Q16)), 4000);
    assert_int_equal(frac_force_to_raw((int32_t)(4000.5 * Q16)), 4000); /* would be 4001 */
    assert_int_equal(frac_force_to_raw(INT32_MAX), 4000);
    assert_int_equal(frac_force_to_raw(INT32_MIN), -4000);
    assert_int_equal(frac_force_to_raw(0), 0);
}

/* ---- the _fast arithmetic variants against their references ---------------- */

static void test_fast_variants_match_their_exact_references(void **state)
{
    test_rng_t rng = { 11u };
    long i;
    size_t a;
    size_t b;
    (void)state;
    for (a = 0; a < TEST_N_SPECIAL; a++) {
        for (b = 0; b < TEST_N_SPECIAL; b++) {
            const int32_t x = k_special_i32[a];
            const int32_t y = k_special_i32[b];
            assert_true(frac_mul_wide_fast(x, y) == (int64_t)x * (int64_t)y);
            assert_true(frac_umul_wide_fast((uint32_t)x, (uint32_t)y) == (uint64_t)(uint32_t)x * (uint32_t)y);
        }
    }
    for (i = 0; i < 2000000; i++) {
        const int32_t x = test_rng_i32_logmag(&rng);
        const int32_t y = test_rng_i32(&rng);
        const uint32_t s = 1u + (test_rng_u32(&rng) % 62u);
        const int64_t p = (int64_t)x * (int64_t)y;
        /* the operand bound of frac_shr_rnd_i64_fast: |x| <= 2^62 + 2^59 (a product plus a shifted term) */
        const int64_t wide = p + (test_rng_i64_logmag(&rng) >> 4);
        frac_status_t s1 = FRAC_STATUS_OK;
        frac_status_t s2 = FRAC_STATUS_OK;
        if ((frac_mul_wide_fast(x, y) != p) || (frac_umul_wide_fast((uint32_t)x, (uint32_t)y) != (uint64_t)(uint32_t)x * (uint32_t)y)) {
            fail_msg("frac_mul_wide_fast/frac_umul_wide_fast(%ld, %ld)", (long)x, (long)y);
        }
        if (frac_shr_rnd_i64_fast(wide, s) != frac_shr_rnd_i64(wide, s)) {
            fail_msg("frac_shr_rnd_i64_fast(%lld, %u)", (long long)wide, (unsigned)s);
        }
        if ((frac_sat32_fast(wide >> (s & 31u), &s1) != frac_sat32(wide >> (s & 31u), &s2)) || (s1 != s2)) {
            fail_msg("frac_sat32_fast(%lld)", (long long)(wide >> (s & 31u)));
        }
        if (frac_shr_rnd_fast(x, 1u + (s % 31u)) != frac_shr_rnd(x, 1u + (s % 31u))) {
            fail_msg("frac_shr_rnd_fast(%ld, %u)", (long)x, (unsigned)(1u + (s % 31u)));
        }
        s1 = FRAC_STATUS_OK;
        s2 = FRAC_STATUS_OK;
        if ((frac_shr_rnd_sat32_fast(wide, s, &s1) != frac_shr_rnd_sat32(wide, s, &s2)) || (s1 != s2)) {
            fail_msg("frac_shr_rnd_sat32_fast(%lld, %u)", (long long)wide, (unsigned)s);
        }
        if ((frac_add_sat_fast(x, y, &s1) != frac_add_sat(x, y, &s2)) ||
            (frac_sub_sat_fast(x, y, &s1) != frac_sub_sat(x, y, &s2)) || (s1 != s2)) {
            fail_msg("frac_add_sat_fast/frac_sub_sat_fast(%ld, %ld)", (long)x, (long)y);
        }
    }
}

/* ---- FAM lookup ------------------------------------------------------------ */

/* Reference interpolation with exact integer floor division (no shifts of negatives). */
static int32_t ref_lookup(const int32_t *t, int32_t z)
{
    int64_t u;
    int64_t k;
    int64_t f;
    int64_t num;
    int64_t q;
    if (z >= (1 << 30)) {
        return t[FRAC_FAM_POINTS - 1u];
    }
    if (z <= -(1 << 30)) {
        return t[0];
    }
    u = (int64_t)z + (1 << 30);
    k = u / (1 << 23);
    f = u - k * (1 << 23);
    num = ((int64_t)t[k + 1] - t[k]) * f + (1 << 22); /* floor(x / 2^23 + 1/2) */
    q = num / (1 << 23);
    if ((num % (1 << 23)) < 0) {
        q -= 1;
    }
    return (int32_t)(t[k] + q);
}

static void test_fam_lookup_exact_at_every_node(void **state)
{
    uint32_t k;
    (void)state;
    for (k = 0u; k < FRAC_FAM_POINTS; k++) {
        const int32_t z = (int32_t)((int64_t)k * (1 << 23) - (1 << 30)); /* z_k = -1 + 2k/256 */
        assert_int_equal(frac_fam_lookup(P->fam_lambda, z), P->fam_lambda[k]);
        assert_int_equal(frac_fam_lookup(P->fam_kd, z), P->fam_kd[k]);
    }
    /* Table 1 at the nodes that fire one rule fully: PB/NB -> (M, M), Z -> (VB, VS) */
    assert_int_equal(P->fam_lambda[0], 5 << 24);
    assert_int_equal(P->fam_lambda[128], 10 << 24);
    assert_int_equal(P->fam_lambda[256], 5 << 24);
    assert_int_equal(P->fam_kd[0], 1600 << 14);
    assert_int_equal(P->fam_kd[128], 800 << 14);
    assert_int_equal(P->fam_kd[64], 1200 << 14); /* z = -0.5: NS -> (B, S) */
    assert_int_equal(P->fam_lambda[192], (int32_t)(7.5 * (1 << 24)));
}

static void test_fam_lookup_interpolates_exactly_between_nodes(void **state)
{
    test_rng_t rng = { 42u };
    int32_t linear[FRAC_FAM_POINTS];
    uint32_t k;
    int i;
    (void)state;
    /* A linear table: t(u) = 1000 + 3 u / 2^23 exactly, so every lookup is exact to the rounding. */
    for (k = 0u; k < FRAC_FAM_POINTS; k++) {
        linear[k] = (int32_t)(1000 + 3 * (int32_t)k) - 400;
    }
    for (i = 0; i < 200000; i++) {
        const int32_t z = (int32_t)(test_rng_u32(&rng) % (1u << 31)) - (1 << 30);
        const int32_t got = frac_fam_lookup(P->fam_lambda, z);
        const int32_t got_kd = frac_fam_lookup(P->fam_kd, z);
        const int64_t u = (int64_t)z + (1 << 30);
        const int64_t exact_lin = 600 * (int64_t)(1 << 23) * 2 + 3 * u * 2; /* 2^24 * t(u) */
        assert_int_equal(got, ref_lookup(P->fam_lambda, z));
        assert_int_equal(got_kd, ref_lookup(P->fam_kd, z));
        /* round half up of t(u) = (2^24 t) / 2^24 */
        assert_int_equal(frac_fam_lookup(linear, z), (int32_t)((exact_lin + (1 << 23)) >> 24));
        /* between the two neighbouring nodes */
        {
            const uint32_t kk = (uint32_t)(u >> 23);
            const int32_t t0 = P->fam_lambda[kk];
            const int32_t t1 = P->fam_lambda[kk + 1u];
            const int32_t lo = (t0 < t1) ? t0 : t1;
            const int32_t hi = (t0 < t1) ? t1 : t0;
            assert_true((got >= lo) && (got <= hi));
        }
    }
    /* midpoint of the first interval: (t0 + t1) / 2 rounded half up */
    assert_int_equal(frac_fam_lookup(P->fam_kd, -(1 << 30) + (1 << 22)),
                     (int32_t)(((int64_t)P->fam_kd[0] + P->fam_kd[1] + 1) >> 1));
}

static void test_fam_lookup_clamps_at_both_ends(void **state)
{
    (void)state;
    assert_int_equal(frac_fam_lookup(P->fam_lambda, INT32_MAX), P->fam_lambda[256]);
    assert_int_equal(frac_fam_lookup(P->fam_lambda, (1 << 30) + 1), P->fam_lambda[256]);
    assert_int_equal(frac_fam_lookup(P->fam_lambda, INT32_MIN), P->fam_lambda[0]);
    assert_int_equal(frac_fam_lookup(P->fam_kd, -(1 << 30) - 12345), P->fam_kd[0]);
    assert_int_equal(frac_fam_lookup(P->fam_kd, (1 << 30) - 1), /* just inside: interpolated, not past t[256] */
                     ref_lookup(P->fam_kd, (1 << 30) - 1));
}

/* ---- z: the saturated-division rule ---------------------------------------- */

#define M_Q28(x) ((int32_t)((x) * 268435456.0))
#define MS_Q27(x) ((int32_t)((x) * 134217728.0))

static void test_schedule_input_saturated_division_rule(void **state)
{
    const int32_t sf1 = P->sf1; /* 100 1/s */
    (void)state;
    /* 0/0 is defined: z = +1 (no division) */
    assert_int_equal(frac_schedule_input(0, 0, sf1), 1 << 30);
    /* e = 0, e_dot != 0: -e_dot * e = 0 >= 0 -> +1 either sign */
    assert_int_equal(frac_schedule_input(0, MS_Q27(0.25), sf1), 1 << 30);
    assert_int_equal(frac_schedule_input(0, -MS_Q27(0.25), sf1), 1 << 30);
    /* e = 1/128 m: -e_dot/e = 100 exactly = SF1 -> boundary belongs to the saturated side: +1 */
    assert_int_equal(frac_schedule_input(M_Q28(1.0 / 128.0), -MS_Q27(100.0 / 128.0), sf1), 1 << 30);
    /* -e_dot/e = -200 -> -1; same sign -> -1 */
    assert_int_equal(frac_schedule_input(M_Q28(1.0 / 128.0), MS_Q27(200.0 / 128.0), sf1), -(1 << 30));
    assert_int_equal(frac_schedule_input(-M_Q28(1.0 / 128.0), -MS_Q27(200.0 / 128.0), sf1), -(1 << 30));
    /* opposite signs, large ratio -> +1 */
    assert_int_equal(frac_schedule_input(-M_Q28(1.0 / 128.0), MS_Q27(3.0), sf1), 1 << 30);
    /* inside: -e_dot/e = 50 -> z = 0.5 exactly; -25 -> -0.25 */
    assert_int_equal(frac_schedule_input(M_Q28(1.0 / 128.0), -MS_Q27(50.0 / 128.0), sf1), 1 << 29);
    assert_int_equal(frac_schedule_input(-M_Q28(1.0 / 128.0), -MS_Q27(25.0 / 128.0), sf1), -(1 << 28));
    /* e_dot = 0, e != 0: z = 0 */
    assert_int_equal(frac_schedule_input(M_Q28(0.01), 0, sf1), 0);
    /* one LSB inside the boundary: z = 104857599 / 104857600 -> 2^30 - 10.24 -> 2^30 - 10 */
    assert_int_equal(frac_schedule_input(M_Q28(1.0 / 128.0), -(MS_Q27(100.0 / 128.0) - 1), sf1), (1 << 30) - 10);
    /* round half up at an exact tie, both signs: SF1 = 4 1/s, e = 4 m (2^30): z = -e_dot_raw / 2 LSB */
    assert_int_equal(frac_schedule_input(1 << 30, -3, 4 * 65536), 2);  /* +1.5 LSB -> 2 */
    assert_int_equal(frac_schedule_input(1 << 30, 3, 4 * 65536), -1);  /* -1.5 LSB -> -1 */
    /* extreme operands: no overflow, result inside [-1, 1] */
    /* e = -8 m, e_dot = -16 m/s: -e_dot/e/SF1 = -0.02 -> -0.02 * 2^30 = -21474836.48 -> -21474836 */
    assert_int_equal(frac_schedule_input(INT32_MIN, INT32_MIN, sf1), -21474836);
    /* 2^48 / (2^31 - 1)^2 * 2^30 = 65536.00006 -> 65536 (den >= 2^32: truncating normalisation) */
    assert_int_equal(frac_schedule_input(INT32_MAX, INT32_MIN, INT32_MAX), 65536);
}

static void test_divlu_matches_64bit_division(void **state)
{
    test_rng_t rng = { 7u };
    static const uint32_t edges_d[] = { 0x80000000u, 0x80000001u, 0xFFFFFFFFu, 0xFFFF0000u, 0x8000FFFFu, 0xC0000000u };
    long i;
    size_t a;
    (void)state;
    for (a = 0; a < sizeof edges_d / sizeof edges_d[0]; a++) {
        const uint32_t d = edges_d[a];
        const uint32_t us[] = { 0u, 1u, d - 1u, d >> 1, 0xFFFFu, 0x10000u, d - 0x10000u };
        size_t b;
        for (b = 0; b < sizeof us / sizeof us[0]; b++) {
            uint32_t rem;
            const uint32_t q = frac_divlu_q32(us[b], d, &rem);
            const uint64_t n = (uint64_t)us[b] << 32;
            assert_true(q == (uint32_t)(n / d));
            assert_true(rem == (uint32_t)(n % d));
        }
    }
    for (i = 0; i < 2000000; i++) {
        const uint32_t d = test_rng_u32(&rng) | 0x80000000u;
        const uint32_t u = (uint32_t)(test_rng_u64(&rng) % d);
        uint32_t rem;
        const uint32_t q = frac_divlu_q32(u, d, &rem);
        const uint64_t n = (uint64_t)u << 32;
        if ((q != (uint32_t)(n / d)) || (rem != (uint32_t)(n % d))) {
            fail_msg("divlu(%lu, %lu) = %lu r %lu, expected %lu r %lu", (unsigned long)u, (unsigned long)d,
                     (unsigned long)q, (unsigned long)rem, (unsigned long)(n / d), (unsigned long)(n % d));
        }
    }
}

static void test_ratio_q30_error_at_most_half_lsb_plus_truncation(void **state)
{
    test_rng_t rng = { 99u };
    double worst = 0.0;
    long i;
    (void)state;
    assert_int_equal(frac_ratio_q30_fast(1u, (uint64_t)1 << 31, 0), 1u);   /* 0.5 LSB -> up */
    assert_int_equal(frac_ratio_q30_fast(5u, 5u, 0), 1u << 30);
    assert_int_equal(frac_ratio_q30_fast(6u, 5u, 0), 1u << 30);
    assert_int_equal(frac_ratio_q30_fast(0u, 12345u, 0), 0u);
    for (i = 0; i < 1000000; i++) {
        const uint64_t den = (test_rng_u64_logmag(&rng) >> 2) | 1u; /* up to 2^62, like SF1 |x_tilde| */
        const uint64_t num = (den > 1u) ? (test_rng_u64(&rng) % den) : 0u;
        const double ref = ldexp((double)num / (double)den, 30);
        const double err = fabs((double)frac_ratio_q30_fast(num, den, 0) - ref);
        if (den < ((uint64_t)1 << 32)) {
            /* exact normalisation: the correctly rounded quotient (double ref error < 1e-6 LSB) */
            assert_true(err <= 0.5 + 1e-6);
        }
        worst = fmax(worst, err);
    }
    printf("frac_ratio_q30_fast: max error %.4f LSB of Q2.30 over 1e6 random num < den <= 2^62\n", worst);
    assert_true(worst <= 1.0);
}

/* ---- fast norm and exp ------------------------------------------------------ */

static void test_norm3_fast_against_exact(void **state)
{
    test_rng_t rng = { 3u };
    double worst_rel_excess = 0.0; /* (err - 1 LSB) / value */
    double worst_lsb_small = 0.0;  /* error in LSB for results < 2^26 */
    long i;
    frac_status_t st = FRAC_STATUS_OK;
    (void)state;
    assert_int_equal(frac_norm3_fast(0, 0, 0, &st), 0);
    assert_int_equal(frac_norm3_fast(3 << 20, 4 << 20, 0, &st), 5 << 20);
    assert_int_equal(frac_norm3_fast(-1, 0, 0, &st), 1);
    assert_int_equal(st, FRAC_STATUS_OK);
    assert_int_equal(frac_norm3_fast(INT32_MIN, INT32_MIN, 0, &st), INT32_MAX);
    assert_int_equal(st, FRAC_STATUS_SATURATED);
    for (i = 0; i < 1000000; i++) {
        frac_status_t s1 = FRAC_STATUS_OK;
        frac_status_t s2 = FRAC_STATUS_OK;
        const int32_t a = test_rng_i32_logmag(&rng) >> 1;
        const int32_t b = test_rng_i32_logmag(&rng) >> 1;
        const int32_t c = test_rng_i32_logmag(&rng) >> 1;
        const int32_t exact = frac_norm3_rnd_sat(a, b, c, &s1);
        const int32_t fast = frac_norm3_fast(a, b, c, &s2);
        const double err = fabs((double)fast - (double)exact);
        if (s1 != s2) {
            fail_msg("norm3(%ld, %ld, %ld): status %lx vs %lx", (long)a, (long)b, (long)c, (unsigned long)s2,
                     (unsigned long)s1);
        }
        if (exact > 0) {
            worst_rel_excess = fmax(worst_rel_excess, (err - 1.0) / (double)exact);
        }
        if (exact < (1 << 26)) {
            worst_lsb_small = fmax(worst_lsb_small, err);
        }
    }
    printf("frac_norm3_fast: error <= 1 LSB + %.3g relative (max); %.1f LSB max below 2^26\n", worst_rel_excess,
           worst_lsb_small);
    assert_true(worst_rel_excess <= ldexp(1.0, -25));
    assert_true(worst_lsb_small <= 1.0);
}

static void test_exp_neg_fast_every_input_within_4_lsb(void **state)
{
    double worst = 0.0;
    int32_t x;
    (void)state;
    assert_int_equal(frac_exp_neg_fast(0), 1 << 30);
    assert_int_equal(frac_exp_neg_fast(-5), 1 << 30);
    assert_int_equal(frac_exp_neg_fast(22 << 16), 0);
    assert_int_equal(frac_exp_neg_fast(INT32_MAX), 0);
    for (x = 0; x <= (22 << 16); x++) {
        const double ref = exp(-ldexp((double)x, -16)) * Q30;
        worst = fmax(worst, fabs((double)frac_exp_neg_fast(x) - ref));
    }
    printf("frac_exp_neg_fast: max error %.3f LSB of Q2.30 over all %d inputs in [0, 22]\n", worst, (22 << 16) + 1);
    assert_true(worst <= 4.0);
}

/* ---- the law ---------------------------------------------------------------- */

static void test_zero_input_gives_zero_force_and_no_adaptation(void **state)
{
    frac_controller c;
    const int16_t raw[4][3] = { { 0, 0, 0 }, { 0, 0, 0 }, { 0, 0, 0 }, { 0, 0, 0 } };
    frac_corner_output out[4];
    int k;
    uint32_t i;
    (void)state;
    init_mode(&c, FRAC_MODE_FUZZY);
    for (k = 0; k < 5000; k++) {
        step_raw(&c, raw, out);
        for (i = 0u; i < 4u; i++) {
            assert_int_equal(out[i].force, 0);
            assert_int_equal(out[i].force_raw, 0);
            assert_int_equal(out[i].saturated, 0);
        }
    }
    for (i = 0u; i < 4u; i++) {
        assert_int_equal(c.corner[i].rho_hat, 0);
        assert_int_equal(c.corner[i].s_int, 0);
        assert_int_equal(c.corner[i].q, 0);
        assert_int_equal(c.corner[i].r, 0);
        assert_int_equal(c.corner[i].sigma, 0);
        assert_int_equal(c.corner[i].rho_d, 0);  /* E - E^2 = 0 at S = 0 */
        assert_int_equal(c.corner[i].z, 1 << 30); /* 0/0 -> +1 -> PB: (M, M) */
        assert_int_equal(c.corner[i].lambda, 5 << 24);
        assert_int_equal(c.corner[i].kd, 1600 << 14);
    }
    assert_int_equal(frac_controller_status(&c), FRAC_STATUS_OK);
}

static const int16_t k_raw_hand[4][3] = {
    { 2000, 1000, 500 },     /* FL: 0.01 m, 0.1 m/s, 0.05 m/s */
    { -1500, -300, 200 },    /* FR: -0.0075 m, -0.03 m/s, 0.02 m/s */
    { 600, 2500, -1200 },    /* RL: 0.003 m, 0.25 m/s, -0.12 m/s */
    { 0, -4000, 3000 },      /* RR: 0 m, -0.4 m/s, 0.3 m/s */
};

static void test_passive_mode_outputs_zero_filters_run_adaptation_frozen(void **state)
{
    frac_controller passive;
    frac_controller fuzzy;
    frac_corner_output out_p[4];
    frac_corner_output out_f[4];
    int k;
    uint32_t i;
    (void)state;
    init_mode(&passive, FRAC_MODE_PASSIVE);
    init_mode(&fuzzy, FRAC_MODE_FUZZY);
    for (k = 0; k < 300; k++) {
        step_raw(&passive, k_raw_hand, out_p);
        step_raw(&fuzzy, k_raw_hand, out_f);
        for (i = 0u; i < 4u; i++) {
            assert_int_equal(out_p[i].force, 0);
            assert_int_equal(out_p[i].force_raw, 0);
            assert_int_equal(out_p[i].saturated, 0);
        }
    }
    for (i = 0u; i < 4u; i++) {
        /* the filters are the same in every mode ... */
        assert_int_equal(passive.corner[i].q, fuzzy.corner[i].q);
        assert_int_equal(passive.corner[i].r, fuzzy.corner[i].r);
        /* ... the adaptation is frozen at its initial value */
        assert_int_equal(passive.corner[i].rho_hat, P->rho_hat_initial);
        assert_int_equal(passive.corner[i].s_int, 0);
        assert_true(fuzzy.corner[i].s_int > 0);
        /* the passive law still computes its diagnostics (constant gains) */
        assert_int_equal(passive.corner[i].lambda, P->constant_lambda);
        assert_int_equal(passive.corner[i].kd, P->constant_kd);
    }
    assert_true(fuzzy.corner[0].rho_hat > 0);
    assert_true(passive.corner[0].q != 0);
    /* switching to fuzzy: bumpless in x_tilde (same filter states) */
    assert_int_equal(frac_controller_set_mode(&passive, FRAC_MODE_FUZZY), FRAC_STATUS_OK);
    step_raw(&passive, k_raw_hand, out_p);
    step_raw(&fuzzy, k_raw_hand, out_f);
    for (i = 0u; i < 4u; i++) {
        assert_int_equal(passive.corner[i].x_tilde, fuzzy.corner[i].x_tilde);
    }
}

static void test_force_saturates_at_4000_n_with_flag(void **state)
{
    frac_controller c;
    frac_corner_output out[4];
    /* 0.16 m, 2.5 m/s, -2.5 m/s: u = 2560 + 3000 - 1469 + 3147 + 20 = 7258 N (derivation in
     * docs/fixed-point.md terms: K0 delta + C0 delta_dot + M0 xr_ddot + K_D sigma + u_d) */
    const int16_t raw[4][3] = { { 32000, 25000, -25000 }, { -32000, -25000, 25000 }, { 100, 0, 0 }, { 0, 0, 0 } };
    (void)state;
    init_mode(&c, FRAC_MODE_FUZZY);
    step_raw(&c, raw, out);
    assert_int_equal(out[0].force, 4000 * 65536);
    assert_int_equal(out[0].force_raw, 4000);
    assert_int_equal(out[0].saturated, 1);
    assert_int_equal(out[1].force, -4000 * 65536);
    assert_int_equal(out[1].force_raw, -4000);
    assert_int_equal(out[1].saturated, 1);
    assert_true(q_to(c.corner[0].force_unsat, 14) > 7000.0); /* the unclamped value is kept */
    assert_true(q_to(c.corner[1].force_unsat, 14) < -7000.0);
    assert_int_equal(out[2].saturated, 0);
    assert_int_equal(out[3].force, 0);
    assert_true((c.corner[0].status & FRAC_LAW_STATUS_FORCE_LIMITED) != 0u);
    assert_true((c.corner[1].status & FRAC_LAW_STATUS_FORCE_LIMITED) != 0u);
    assert_true((c.corner[2].status & FRAC_LAW_STATUS_FORCE_LIMITED) == 0u);
    assert_true((c.corner[0].status & FRAC_STATUS_SATURATED) == 0u); /* only the output clamp acted */
    /* the flag is sticky, the per-step bit is not */
    step_raw(&c, k_raw_hand, out);
    assert_int_equal(out[0].saturated, 0);
    assert_true((c.corner[0].status & FRAC_LAW_STATUS_FORCE_LIMITED) != 0u);
    frac_controller_clear_status(&c);
    assert_int_equal(frac_controller_status(&c), FRAC_STATUS_OK);
}

/*
 * Three steps from zero states with the inputs k_raw_hand, fuzzy mode.
 *
 * Step 0 by hand (all states 0, so x_tilde = 0, e = 0 -> z = +1 -> lambda = 5 1/s,
 * K_D = 1600 N s/m; rho_hat = 0 -> u_p = 0; S = 0 -> rho_d2 = 0):
 *   FL: delta = 0.01, delta_dot = 0.1, v = 0.05
 *       xd_dot = -0.01/0.3 = -0.033333; x_tilde_dot = xd_dot - v = -0.083333 = sigma
 *       xd_ddot = (v - delta_dot - xd_dot)/0.3 = -0.055556; xr_ddot = xd_ddot + 5 sigma = -0.472222
 *       u0 = 16000*0.01 + 1200*0.1 + 290.909*(-0.472222) = 142.626
 *       K_D sigma = -133.333; u_d = 10|sigma| sign(sigma) = -0.833333 (|sigma| > eps_d)
 *       u = 8.45960 N -> frame 8 N
 *   FR: delta = -0.0075, delta_dot = -0.03, v = 0.02: xd_dot = 0.025, sigma = 0.005 (< eps_d),
 *       xd_ddot = 0.083333, xr_ddot = 0.108333, u0 = -120 - 36 + 254.545*0.108333 = -128.424,
 *       K_D sigma = 8, u_d = 0.05 * 0.005/0.012 = 0.020833: u = -120.40341 N -> -120
 * Steps 1 and 2 (filters and rho_hat moved) and RL, RR: the float reference
 * (frac.controllers.FracController, same raw-derived inputs), printed to 1e-10.
 */
static void test_three_control_steps_match_hand_and_float_reference(void **state)
{
    static const double expected[3][4] = {
        { 8.4595959596, -120.4034090909, 579.5242424242, -1106.2323232323 },
        { 8.3707107929, -120.3970854175, 579.6711782255, -1106.6835864687 },
        { 8.2821209804, -120.3907826558, 579.8176259562, -1107.1333516917 },
    };
    static const int16_t expected_raw[3][4] = {
        { 8, -120, 580, -1106 },
        { 8, -120, 580, -1107 },
        { 8, -120, 580, -1107 },
    };
    frac_controller c;
    frac_corner_output out[4];
    int k;
    uint32_t i;
    double worst = 0.0;
    (void)state;
    init_mode(&c, FRAC_MODE_FUZZY);
    for (k = 0; k < 3; k++) {
        step_raw(&c, k_raw_hand, out);
        for (i = 0u; i < 4u; i++) {
            const double got = q_to(out[i].force, 16);
            worst = fmax(worst, fabs(got - expected[k][i]));
            assert_true(fabs(got - expected[k][i]) <= 0.005);
            assert_int_equal(out[i].force_raw, expected_raw[k][i]);
        }
    }
    /* step-0 diagnostics of FL: sigma = -1/12 m/s, lambda = 5, xr_ddot = -0.472222 */
    init_mode(&c, FRAC_MODE_FUZZY);
    step_raw(&c, k_raw_hand, out);
    assert_true(fabs(q_to(c.corner[0].sigma, 26) + 1.0 / 12.0) < 1e-7);
    assert_true(fabs(q_to(c.corner[0].xr_ddot, 24) + 0.4722222222) < 1e-6);
    assert_true(fabs(q_to(c.corner[0].rho_d, 16) - 0.8333333333) < 1e-4);
    /* adaptation after step 0: rho_hat = T alpha1 n |sigma| = 0.001*0.975*0.482794*0.083333 = 3.92273e-5,
     * to 2 LSB of Q6.26 (w is rounded to Q16.16, the increment to Q6.26) */
    assert_true(fabs(q_to(c.corner[0].rho_hat, 26) - 3.9227330630e-05) <= ldexp(2.0, -26));
    assert_int_equal(c.corner[1].rho_hat, 0); /* FR: n |sigma| = 5.6e-4 < eps_p: dead zone */
    printf("hand-checked steps: max |force - reference| = %.6f N\n", worst);
}

/* eq. 13: rho_d = B1 |sigma| + (psi^2/gamma)(E - E^2), E = exp(-gamma S) with S of the previous step */
static void test_rho_d_follows_eq13_as_s_grows(void **state)
{
    frac_controller c;
    frac_corner_output out[4];
    int k;
    uint32_t i;
    double worst = 0.0;
    double max_d2 = 0.0;
    (void)state;
    init_mode(&c, FRAC_MODE_FUZZY);
    for (k = 0; k < 4000; k++) {
        int32_t s_before[4];
        for (i = 0u; i < 4u; i++) {
            s_before[i] = c.corner[i].s_int;
        }
        step_raw(&c, k_raw_hand, out);
        if ((k % 97) != 0) {
            continue;
        }
        for (i = 0u; i < 4u; i++) {
            const double s = q_to(s_before[i], 26); /* gamma = psi = 1 */
            const double e = exp(-s);
            const double d2 = e - e * e;
            const double ref = 10.0 * fabs(q_to(c.corner[i].sigma, 26)) + d2;
            worst = fmax(worst, fabs(q_to(c.corner[i].rho_d, 16) - ref));
            max_d2 = fmax(max_d2, d2);
        }
    }
    printf("rho_d vs eq. 13: max error %.2e N, rho_d2 up to %.3f N\n", worst, max_d2);
    assert_true(max_d2 > 0.2); /* S passed through ln 2 where E - E^2 peaks at 1/4 */
    assert_true(worst <= 5e-5);
}

static void test_reset_adaptation_keeps_filters(void **state)
{
    frac_controller c;
    frac_corner_output out[4];
    int32_t q0;
    int32_t r0;
    int k;
    (void)state;
    init_mode(&c, FRAC_MODE_CONSTANT_GAINS);
    for (k = 0; k < 100; k++) {
        step_raw(&c, k_raw_hand, out);
    }
    q0 = c.corner[2].q;
    r0 = c.corner[2].r;
    assert_true(c.corner[2].rho_hat > 0);
    assert_true(c.corner[2].s_int > 0);
    frac_controller_reset_adaptation(&c);
    assert_int_equal(c.corner[2].rho_hat, P->rho_hat_initial);
    assert_int_equal(c.corner[2].s_int, 0);
    assert_int_equal(c.corner[2].q, q0);
    assert_int_equal(c.corner[2].r, r0);
    frac_controller_reset(&c);
    assert_int_equal(c.corner[2].q, 0);
    assert_int_equal(c.mode, FRAC_MODE_CONSTANT_GAINS);
}

static void test_bad_params_and_bad_mode_are_refused(void **state)
{
    frac_controller c;
    frac_params bad = frac_default_params;
    frac_corner_output out[4];
    (void)state;
    assert_int_equal(frac_controller_init(&c, NULL), FRAC_LAW_STATUS_BAD_PARAMS);
    step_raw(&c, k_raw_hand, out);
    assert_int_equal(out[0].force, 0);
    assert_int_equal(out[3].force_raw, 0);
    assert_true((frac_controller_status(&c) & FRAC_LAW_STATUS_BAD_PARAMS) != 0u);
    bad.version = 0u;
    assert_int_equal(frac_controller_init(&c, &bad), FRAC_LAW_STATUS_BAD_PARAMS);
    bad = frac_default_params;
    bad.force_limit = 4001 * 65536; /* above the frame's range */
    assert_int_equal(frac_params_check(&bad), FRAC_LAW_STATUS_BAD_PARAMS);
    bad = frac_default_params;
    bad.fam_kd = NULL;
    assert_int_equal(frac_params_check(&bad), FRAC_LAW_STATUS_BAD_PARAMS);
    bad = frac_default_params;
    bad.beta_c = -1; /* the damping-split low-pass coefficient is in [0, 1) */
    assert_int_equal(frac_params_check(&bad), FRAC_LAW_STATUS_BAD_PARAMS);
    bad = frac_default_params;
    bad.c0_hi[3] = -1;
    assert_int_equal(frac_params_check(&bad), FRAC_LAW_STATUS_BAD_PARAMS);
    assert_int_equal(frac_params_check(&frac_default_params), FRAC_STATUS_OK);
    init_mode(&c, FRAC_MODE_CONSTANT_GAINS);
    assert_int_equal(frac_controller_set_mode(&c, 7u), FRAC_LAW_STATUS_BAD_MODE);
    assert_int_equal(c.mode, FRAC_MODE_CONSTANT_GAINS);
    assert_true((frac_controller_status(&c) & FRAC_LAW_STATUS_BAD_MODE) != 0u);
}

/* Extreme raw inputs for many steps: bounded output, documented flags only, states in range. */
/*
 * 60 000 steps of full-scale, sign-flipping and random raw frames with params p. With
 * arith_clear, no intermediate may leave its format (the paper's parameters: the ranges of
 * docs/fixed-point.md hold at full scale); otherwise an intermediate may saturate, and then it
 * must say so (FRAC_STATUS_SATURATED) while every output and state stays in its documented range.
 */
static void extreme_raw_inputs(const frac_params *p, int arith_clear)
{
    static const int16_t ext[] = { INT16_MIN, INT16_MAX, 0, -1, 1 };
    frac_controller c;
    frac_corner_output out[4];
    test_rng_t rng = { 2024u };
    int16_t raw[4][3];
    long k;
    uint32_t i;
    uint32_t j;
    long n_limited = 0;
    assert_int_equal(frac_controller_init(&c, p), FRAC_STATUS_OK);
    assert_int_equal(frac_controller_set_mode(&c, FRAC_MODE_FUZZY), FRAC_STATUS_OK);
    for (k = 0; k < 60000; k++) {
        const long phase = k / 10000;
        for (i = 0u; i < 4u; i++) {
            for (j = 0u; j < 3u; j++) {
                int16_t v;
                if (phase == 0) {
                    v = INT16_MAX; /* everything at +full scale */
                } else if (phase == 1) {
                    v = INT16_MIN;
                } else if (phase == 2) {
                    v = ((k & 1) != 0) ? INT16_MAX : INT16_MIN; /* flip every step */
                } else if (phase == 3) {
                    v = ext[test_rng_u32(&rng) % 5u];
                } else if (phase == 4) {
                    v = (int16_t)(test_rng_u32(&rng) >> 16);
                } else {
                    v = (j == 0u) ? INT16_MAX : (((k / 37) & 1) != 0 ? INT16_MIN : INT16_MAX);
                }
                raw[i][j] = v;
            }
        }
        if ((k % 20000) == 19999) {
            assert_int_equal(frac_controller_set_mode(&c, (k % 40000) == 19999 ? FRAC_MODE_CONSTANT_GAINS : FRAC_MODE_FUZZY),
                             FRAC_STATUS_OK);
        }
        step_raw(&c, (const int16_t(*)[3])raw, out);
        for (i = 0u; i < 4u; i++) {
            const frac_corner *cc = &c.corner[i];
            assert_true((out[i].force >= -p->force_limit) && (out[i].force <= p->force_limit));
            assert_true((out[i].force_raw >= -4000) && (out[i].force_raw <= 4000));
            n_limited += out[i].saturated;
            /* documented state ranges (docs/fixed-point.md): q in +-3.2768 m/s, r in +-0.16384 m */
            assert_true((cc->q >= -1759218605) && (cc->q <= 1759218605));
            assert_true((cc->r >= -351843721) && (cc->r <= 351843721));
            assert_true((cc->rho_hat >= 0) && (cc->rho_hat <= p->rho_hat_max));
            assert_true((cc->s_int >= 0) && (cc->s_int <= p->s_max));
            assert_true((cc->z >= -(1 << 30)) && (cc->z <= (1 << 30)));
        }
    }
    printf("extreme inputs: %ld of %ld corner steps clamped; status 0x%lx\n", n_limited, 4L * 60000L,
           (unsigned long)frac_controller_status(&c));
    assert_true(n_limited > 1000);
    for (i = 0u; i < 4u; i++) {
        const frac_status_t st = c.corner[i].status;
        assert_true((st & FRAC_LAW_STATUS_FORCE_LIMITED) != 0u);
        assert_true((st & FRAC_LAW_STATUS_RHO_LIMITED) != 0u);
        assert_true((st & FRAC_LAW_STATUS_S_LIMITED) != 0u);
        if (arith_clear != 0) {
            /* no intermediate left its format: the ranges of docs/fixed-point.md hold at full scale */
            assert_true((st & FRAC_STATUS_ARITH_MASK) == 0u);
        }
        assert_int_equal(c.corner[i].rho_hat, p->rho_hat_max);
        assert_int_equal(c.corner[i].s_int, p->s_max);
    }
}

static void test_extreme_raw_inputs_for_many_steps(void **state)
{
    (void)state;
    extreme_raw_inputs(&frac_paper_params, 1);
}

/* The default calibration (tau0 = 0.63 s, lambda up to 23.7 1/s): sigma = x_tilde_dot + lambda
 * x_tilde leaves Q6.26 (+-32 m/s) when the upper-end velocity sits at full scale (3.28 m/s) for
 * seconds, a state no car reaches (docs/fixed-point.md); it saturates, flags, and the output
 * stays within +-F_max. */
static void test_extreme_raw_inputs_for_many_steps_default_calibration(void **state)
{
    (void)state;
    extreme_raw_inputs(&frac_default_params, 0);
}

/* Inputs set directly (not from raw) at the int32 extremes: still no UB, bounded output. */
static void test_int32_extreme_inputs_saturate_with_flags(void **state)
{
    frac_controller c;
    frac_corner_input in[4];
    frac_corner_output out[4];
    int k;
    uint32_t i;
    (void)state;
    init_mode(&c, FRAC_MODE_FUZZY);
    for (k = 0; k < 2000; k++) {
        for (i = 0u; i < 4u; i++) {
            const int32_t big = ((k + (int)i) & 1) ? INT32_MAX : INT32_MIN;
            in[i].delta = big;
            in[i].delta_dot = (i & 1u) ? big : ~big;
            in[i].velocity = (k & 2) ? big : INT32_MIN;
        }
        frac_controller_step(&c, in, out);
        for (i = 0u; i < 4u; i++) {
            assert_true((out[i].force_raw >= -4000) && (out[i].force_raw <= 4000));
        }
    }
    assert_true((frac_controller_status(&c) & FRAC_STATUS_SATURATED) != 0u);
}

/* ---- parameter checks, projections and in-law saturations (issue 11) ------- */

/*
 * frac_params_check, one condition at a time (docs/fixed-point.md "Parameters"): each field is
 * set to the first value outside its constraint (refused) and to the nearest value inside it
 * (accepted), the rest being the default calibration. Removing any one condition, moving its
 * bound by one LSB or making it strict/non-strict fails one of the two.
 */
#define REFUSE(field, value)                                                       \
    do {                                                                          \
        frac_params bad_ = frac_default_params;                                  \
        bad_.field = (value);                                                     \
        if (frac_params_check(&bad_) != FRAC_LAW_STATUS_BAD_PARAMS) {             \
            fail_msg("params_check accepted " #field " = %lld", (long long)(value)); \
        }                                                                         \
    } while (0)
#define ACCEPT(field, value)                                                       \
    do {                                                                          \
        frac_params ok_ = frac_default_params;                                   \
        ok_.field = (value);                                                      \
        if (frac_params_check(&ok_) != FRAC_STATUS_OK) {                          \
            fail_msg("params_check refused " #field " = %lld", (long long)(value)); \
        }                                                                         \
    } while (0)

static void test_params_check_each_condition_at_its_bound(void **state)
{
    const int32_t f_max = FRAC_FORCE_RAW_MAX * 65536;
    const int64_t eps_p_one = (int64_t)1 << FRAC_F_M;
    uint32_t i;
    (void)state;
    assert_int_equal(frac_params_check(NULL), FRAC_LAW_STATUS_BAD_PARAMS);
    assert_int_equal(frac_params_check(&frac_default_params), FRAC_STATUS_OK);
    assert_int_equal(frac_params_check(&frac_paper_params), FRAC_STATUS_OK);
    REFUSE(version, FRAC_PARAMS_VERSION - 1u);
    REFUSE(version, FRAC_PARAMS_VERSION + 1u);
    REFUSE(fam_lambda, NULL);
    REFUSE(fam_kd, NULL);
    /* > 0 */
    REFUSE(beta, 0);
    ACCEPT(beta, 1);
    REFUSE(tau, 0);
    ACCEPT(tau, 1);
    REFUSE(inv_tau, 0);
    ACCEPT(inv_tau, 1);
    REFUSE(sf1, 0);
    ACCEPT(sf1, 1);
    REFUSE(eps_d, 0);
    ACCEPT(eps_d, 1);
    REFUSE(inv_eps_d, 0);
    ACCEPT(inv_eps_d, 1);
    REFUSE(inv_eps_p, 0);
    ACCEPT(inv_eps_p, 1);
    REFUSE(period, 0);
    ACCEPT(period, 1);
    REFUSE(gamma, 0);
    ACCEPT(gamma, 1);
    REFUSE(s_max, 0);
    ACCEPT(s_max, 1);
    /* >= 0 */
    REFUSE(beta_c, -1);
    ACCEPT(beta_c, 0); /* f_c = 0: no split */
    REFUSE(t_alpha1, -1);
    ACCEPT(t_alpha1, 0);
    REFUSE(t_leak, -1);
    ACCEPT(t_leak, 0);
    REFUSE(psi2_over_gamma, -1);
    ACCEPT(psi2_over_gamma, 0);
    REFUSE(b1, -1);
    ACCEPT(b1, 0);
    REFUSE(constant_lambda, -1);
    ACCEPT(constant_lambda, 0);
    REFUSE(constant_kd, -1);
    ACCEPT(constant_kd, 0);
    /* 0 <= rho_hat(0) <= rho_hat_max (default: rho_hat(0) = 0, rho_hat_max = 25) */
    REFUSE(rho_hat_initial, -1);
    ACCEPT(rho_hat_initial, frac_default_params.rho_hat_max);
    REFUSE(rho_hat_initial, frac_default_params.rho_hat_max + 1);
    ACCEPT(rho_hat_max, 0);
    REFUSE(rho_hat_max, -1);
    /* F_max: whole newtons in (0, FRAC_FORCE_RAW_MAX] */
    REFUSE(force_limit, 0);
    REFUSE(force_limit, -65536);
    ACCEPT(force_limit, 65536);
    ACCEPT(force_limit, f_max);
    REFUSE(force_limit, f_max + 65536);
    REFUSE(force_limit, 65536 + 1);      /* fractional newtons: each bit of the low half */
    REFUSE(force_limit, 65536 + 0x8000);
    REFUSE(force_limit, 2 * 65536 - 1);
    /* eps_p in (0, 1) with 49 fraction bits */
    REFUSE(eps_p, 0);
    ACCEPT(eps_p, 1);
    ACCEPT(eps_p, eps_p_one - 1);
    REFUSE(eps_p, eps_p_one);
    /* per corner, every corner: K0, C0, C0_hi >= 0, M0 > 0 */
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        REFUSE(k0[i], -1);
        ACCEPT(k0[i], 0);
        REFUSE(c0[i], -1);
        ACCEPT(c0[i], 0);
        REFUSE(c0_hi[i], -1);
        ACCEPT(c0_hi[i], 0);
        REFUSE(m0[i], 0);
        ACCEPT(m0[i], 1);
    }
}

#undef REFUSE
#undef ACCEPT

/* One step of one corner; returns the status flags this step raised. */
static frac_status_t corner_once(frac_corner *c, const frac_params *p, frac_mode_t mode, int32_t delta,
                                 int32_t delta_dot, int32_t velocity, frac_corner_output *out)
{
    frac_corner_input in;
    in.delta = delta;
    in.delta_dot = delta_dot;
    in.velocity = velocity;
    c->status = FRAC_STATUS_OK;
    frac_corner_step(c, p, mode, &in, out);
    return c->status;
}

/* corner->index selects K0, C0, M0; an index outside 0..3 (init or a corrupted state) means corner 0. */
static void test_corner_index_out_of_range_selects_corner_0(void **state)
{
    const frac_corner_input in = frac_input_from_raw(2000, 1000, 500);
    frac_corner c0;
    frac_corner c3;
    frac_corner bad;
    frac_corner_output o0;
    frac_corner_output o3;
    frac_corner_output ob;
    (void)state;
    frac_corner_init(&bad, &frac_default_params, FRAC_N_CORNERS);
    assert_int_equal(bad.index, 0u);
    frac_corner_init(&bad, &frac_default_params, 255u);
    assert_int_equal(bad.index, 0u);
    frac_corner_init(&c3, &frac_default_params, 3u);
    assert_int_equal(c3.index, 3u);
    frac_corner_init(&c0, &frac_default_params, 0u);
    bad.index = 9u; /* as if the state were overwritten */
    frac_corner_step(&c0, &frac_default_params, FRAC_MODE_FUZZY, &in, &o0);
    frac_corner_step(&c3, &frac_default_params, FRAC_MODE_FUZZY, &in, &o3);
    frac_corner_step(&bad, &frac_default_params, FRAC_MODE_FUZZY, &in, &ob);
    assert_int_equal(ob.force, o0.force);
    assert_int_equal(bad.force_unsat, c0.force_unsat);
    assert_true(o3.force != o0.force); /* M0 and C0 differ front/rear: the index matters */
    assert_int_equal(bad.status, FRAC_STATUS_OK);
}

/* With refused params the adaptation resets to rho_hat = 0 and clearing the status keeps BAD_PARAMS. */
static void test_refused_params_reset_and_clear_keep_bad_params(void **state)
{
    frac_controller c;
    uint32_t i;
    (void)state;
    assert_int_equal(frac_controller_init(&c, NULL), FRAC_LAW_STATUS_BAD_PARAMS);
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        c.corner[i].rho_hat = 12345;
        c.corner[i].s_int = 678;
        c.corner[i].status = FRAC_LAW_STATUS_S_LIMITED;
    }
    frac_controller_reset_adaptation(&c);
    for (i = 0u; i < FRAC_N_CORNERS; i++) {
        assert_int_equal(c.corner[i].rho_hat, 0);
        assert_int_equal(c.corner[i].s_int, 0);
    }
    frac_controller_clear_status(&c);
    assert_int_equal(frac_controller_status(&c), FRAC_LAW_STATUS_BAD_PARAMS);
}

/* Leakage (docs/control-law.md section 3): rho_hat <- rho_hat - T l rho_hat, rounded half up to Q6.26
 * (T l in ). Zero input: n = 0, so no growth and no force; rho_hat decays exactly. */
static void test_leakage_decays_rho_hat_exactly(void **state)
{
    frac_params p = frac_paper_params;
    frac_corner c;
    frac_corner_output out;
    int64_t ref;
    int k;
    (void)state;
    p.t_leak = (int32_t)1 << 30; /* T l = 1/64 */
    p.rho_hat_initial = 10 << 26;
    assert_int_equal(frac_params_check(&p), FRAC_STATUS_OK);
    frac_corner_init(&c, &p, 0u);
    ref = p.rho_hat_initial;
    for (k = 0; k < 300; k++) {
        assert_int_equal(corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, 0, 0, 0, &out), FRAC_STATUS_OK);
        ref -= (p.t_leak * ref + ((int64_t)1 << 35)) >> 36; /* ref >= 0: the shift is a floor */
        assert_int_equal(c.rho_hat, (int32_t)ref);
        assert_int_equal(out.force, 0);
    }
    assert_true(ref < (10 << 26) / 100); /* (63/64)^300 = 0.87 % */
    /* the leakage is part of the adaptation: frozen in passive mode */
    c.rho_hat = 10 << 26;
    (void)corner_once(&c, &p, FRAC_MODE_PASSIVE, 0, 0, 0, &out);
    assert_int_equal(c.rho_hat, 10 << 26);
    /* l = 0 (the paper's law): rho_hat stays */
    p.t_leak = 0;
    (void)corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, 0, 0, 0, &out);
    assert_int_equal(c.rho_hat, 10 << 26);
}

/* The projection keeps rho_hat in [0, rho_hat_max]: a negative state (never produced by the law,
 * only by a state written from outside) goes back to 0 without a flag; above rho_hat_max it goes
 * to rho_hat_max with FRAC_LAW_STATUS_RHO_LIMITED. */
static void test_rho_hat_projection_at_both_bounds(void **state)
{
    const frac_corner_input in = frac_input_from_raw(2000, 1000, 500); /* FL of k_raw_hand: n |sigma| > eps_p */
    frac_params p = frac_paper_params;
    frac_corner c;
    frac_corner_output out;
    int32_t inc;
    (void)state;
    frac_corner_init(&c, &p, 0u);
    c.rho_hat = -1;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, 0, 0, 0, &out), FRAC_STATUS_OK);
    assert_int_equal(c.rho_hat, 0);
    c.rho_hat = INT32_MIN;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, 0, 0, 0, &out), FRAC_STATUS_OK);
    assert_int_equal(c.rho_hat, 0);
    /* the growth of one step from 0 */
    frac_corner_init(&c, &p, 0u);
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out), FRAC_STATUS_OK);
    inc = c.rho_hat;
    assert_true(inc > 0);
    /* ending exactly at rho_hat_max: no projection, no flag */
    frac_corner_init(&c, &p, 0u);
    c.rho_hat = p.rho_hat_max - inc;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out), FRAC_STATUS_OK);
    assert_int_equal(c.rho_hat, p.rho_hat_max);
    /* one LSB beyond: projected, flagged */
    frac_corner_init(&c, &p, 0u);
    c.rho_hat = p.rho_hat_max - inc + 1;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out),
                     FRAC_LAW_STATUS_RHO_LIMITED);
    assert_int_equal(c.rho_hat, p.rho_hat_max);
    /* rho_hat_max = 32 - LSB (the top of Q6.26): rho_hat + T alpha1 w saturates first, then stays at
     * the bound, FRAC_STATUS_SATURATED set and no projection needed */
    p.rho_hat_max = INT32_MAX;
    assert_int_equal(frac_params_check(&p), FRAC_STATUS_OK);
    frac_corner_init(&c, &p, 0u);
    c.rho_hat = INT32_MAX - inc + 1;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out),
                     FRAC_STATUS_SATURATED);
    assert_int_equal(c.rho_hat, INT32_MAX);
    /* T alpha1 at the top of Q-4.36 (1/32) and w = n |sigma| > 1024: the increment T alpha1 w itself
     * leaves Q6.26 and saturates; the projection then acts. x_tilde = -tau q = 1.2 m (q = -4 m/s),
     * lambda = 20 1/s: sigma = 24 m/s; delta_dot = -15 m/s: xr_ddot = 50 m/s^2, n = 52.2, w = 1253. */
    p = frac_paper_params;
    p.t_alpha1 = INT32_MAX;
    p.constant_lambda = 20 << 24;
    frac_corner_init(&c, &p, 0u);
    c.q = INT32_MIN;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, 0, -15 * (1 << 27), INT32_MIN / 4, &out),
                     FRAC_STATUS_SATURATED | FRAC_LAW_STATUS_RHO_LIMITED | FRAC_LAW_STATUS_FORCE_LIMITED);
    assert_true(c.sigma > 23 * (1 << 26));
    assert_int_equal(c.rho_hat, p.rho_hat_max);
}

/* S <- min(S + T |sigma|, S_max) (eq. 13): T |sigma| rounded half up to Q6.26; reaching S_max sets
 * FRAC_LAW_STATUS_S_LIMITED; with S_max at the top of Q6.26 the sum saturates first. */
static void test_s_clamp_at_s_max(void **state)
{
    const frac_corner_input in = frac_input_from_raw(2000, 1000, 500);
    frac_params p = frac_paper_params;
    frac_corner c;
    frac_corner_output out;
    int32_t inc;
    int64_t ref;
    (void)state;
    frac_corner_init(&c, &p, 0u);
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out), FRAC_STATUS_OK);
    inc = c.s_int;
    ref = ((int64_t)p.period * (c.sigma < 0 ? -(int64_t)c.sigma : c.sigma) + ((int64_t)1 << 35)) >> 36;
    assert_int_equal(inc, (int32_t)ref);
    assert_true(inc > 1000);
    frac_corner_init(&c, &p, 0u);
    c.s_int = p.s_max - inc - 1;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out), FRAC_STATUS_OK);
    assert_int_equal(c.s_int, p.s_max - 1);
    frac_corner_init(&c, &p, 0u);
    c.s_int = p.s_max - inc;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out),
                     FRAC_LAW_STATUS_S_LIMITED);
    assert_int_equal(c.s_int, p.s_max);
    frac_corner_init(&c, &p, 0u);
    c.s_int = p.s_max - inc + 1;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out),
                     FRAC_LAW_STATUS_S_LIMITED);
    assert_int_equal(c.s_int, p.s_max);
    /* S_max = 32 m - LSB */
    p.s_max = INT32_MAX;
    assert_int_equal(frac_params_check(&p), FRAC_STATUS_OK);
    frac_corner_init(&c, &p, 0u);
    c.s_int = INT32_MAX - 1;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out),
                     FRAC_STATUS_SATURATED | FRAC_LAW_STATUS_S_LIMITED);
    assert_int_equal(c.s_int, INT32_MAX);
}

/* delta + x_tilde (Q4.28) leaves its format: clamped to -8 m, so xd_dot = 8 m / tau exactly, flagged.
 * tau = 2 s and q = 4 m/s - LSB give x_tilde = -(8 m - LSB) without saturation; delta = -1 m. */
static void test_delta_plus_x_tilde_saturates_with_flag(void **state)
{
    frac_params p = frac_paper_params;
    frac_corner c;
    frac_corner_output out;
    (void)state;
    p.tau = 2 << 28;
    p.inv_tau = 1 << 23;   /* 0.5 1/s */
    p.constant_lambda = 0; /* sigma = x_tilde_dot stays inside Q6.26 */
    assert_int_equal(frac_params_check(&p), FRAC_STATUS_OK);
    frac_corner_init(&c, &p, 0u);
    c.q = INT32_MAX;
    assert_int_equal(corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, INT32_MIN, 0, 0, &out),
                     FRAC_STATUS_SATURATED | FRAC_LAW_STATUS_FORCE_LIMITED);
    assert_int_equal(c.x_tilde, INT32_MIN + 1);  /* itself in range */
    assert_int_equal(c.x_tilde_dot, 1 << 29);    /* xd_dot = -(-8 m) * 0.5 1/s = 4 m/s, v = 0 */
    assert_int_equal(out.force, -p.force_limit);
}

/* The damping split (docs/control-law.md section 3): b = LPF_fc(delta_dot), b += beta_c (delta_dot - b)
 * rounded half up to Q5.27; b = 0 for ever with f_c = 0 (beta_c = 0), where C0 then has no effect. */
static void test_damping_split_filter_and_f_c_zero(void **state)
{
    const frac_corner_input in = frac_input_from_raw(2000, 1000, 500);
    frac_params p = frac_default_params;
    frac_params p2;
    frac_corner c;
    frac_corner c2;
    frac_corner_output out;
    frac_corner_output out2;
    int64_t b_ref = 0;
    int k;
    int differ = 0;
    (void)state;
    frac_corner_init(&c, &p, 0u);
    for (k = 0; k < 50; k++) {
        (void)corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out);
        b_ref += ((int64_t)p.beta_c * ((int64_t)in.delta_dot - b_ref) + ((int64_t)1 << 30)) >> 31;
        assert_int_equal(c.b, (int32_t)b_ref);
    }
    assert_true(c.b > in.delta_dot / 2);
    /* f_c > 0: C0 acts on b (from the second step on) */
    p2 = p;
    p2.c0[0] = 2 * p.c0[0];
    frac_corner_init(&c, &p, 0u);
    frac_corner_init(&c2, &p2, 0u);
    for (k = 0; k < 5; k++) {
        (void)corner_once(&c, &p, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out);
        (void)corner_once(&c2, &p2, FRAC_MODE_FUZZY, in.delta, in.delta_dot, in.velocity, &out2);
        differ |= (out.force != out2.force);
    }
    assert_true(differ);
    /* f_c = 0: b stays 0 in every mode and C0 has no effect */
    p.beta_c = 0;
    p2.beta_c = 0;
    frac_corner_init(&c, &p, 0u);
    frac_corner_init(&c2, &p2, 0u);
    for (k = 0; k < 50; k++) {
        const frac_mode_t mode = (k < 25) ? FRAC_MODE_FUZZY : FRAC_MODE_PASSIVE;
        (void)corner_once(&c, &p, mode, in.delta, in.delta_dot, in.velocity, &out);
        (void)corner_once(&c2, &p2, mode, in.delta, in.delta_dot, in.velocity, &out2);
        assert_int_equal(c.b, 0);
        assert_int_equal(out.force, out2.force);
        assert_int_equal(c.force_unsat, c2.force_unsat);
    }
}

/* delta_dot - b (Q5.27) leaves its format when b sits at the other end of the int32 input range:
 * clamped to 16 m/s - LSB and flagged, so b moves up by beta_c (16 m/s) (not down, as a wrap would). */
static void test_damping_split_difference_saturates_with_flag(void **state)
{
    frac_params p = frac_paper_params;
    frac_corner c;
    frac_corner_output out;
    (void)state;
    p.beta_c = 1 << 30; /* 0.5 */
    frac_corner_init(&c, &p, 0u);
    c.b = INT32_MIN;
    assert_true((corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, 0, INT32_MAX, 0, &out) & FRAC_STATUS_SATURATED) != 0u);
    /* b + round(2^30 (2^31 - 1) / 2^31) = INT32_MIN + 2^30 (2^30 - 1/2 rounds up) */
    assert_int_equal(c.b, INT32_MIN + (1 << 30));
    /* the same step with b = 0 raises no arithmetic flag */
    frac_corner_init(&c, &p, 0u);
    assert_true((corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, 0, INT32_MAX, 0, &out) & FRAC_STATUS_SATURATED) == 0u);
    assert_int_equal(c.b, (1 << 30)); /* round((2^31 - 1) / 2) = 2^30 */
}

/* r += beta (delta - r): with beta >= 3/4 the rounding of the increment can carry r past the top of
 * Q1.31 (delta - r = 1 LSB -> increment 2 LSB): clamped, flagged. With delta - r = 2 m the increment
 * itself (beta (delta - r) >= 1 m) leaves Q1.31 and saturates. */
static void test_reference_filter_r_saturates_with_flag(void **state)
{
    frac_params p = frac_paper_params;
    frac_corner c;
    frac_corner_output out;
    (void)state;
    p.beta = 1717986918; /* 0.8 */
    assert_int_equal(frac_params_check(&p), FRAC_STATUS_OK);
    frac_corner_init(&c, &p, 0u);
    c.r = INT32_MAX - 1;
    assert_true((corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, INT32_MAX, 0, 0, &out) & FRAC_STATUS_SATURATED) != 0u);
    assert_int_equal(c.r, INT32_MAX);
    /* one LSB lower, no carry past the top: r + 2 LSB, no flag from the filter */
    frac_corner_init(&c, &p, 0u);
    c.r = INT32_MAX - 2;
    assert_true((corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, INT32_MAX - 1, 0, 0, &out) & FRAC_STATUS_SATURATED) ==
                0u);
    assert_int_equal(c.r, INT32_MAX);
    /* r = -1 m, delta = 1 m - LSB: (delta - r) / 2 saturates to 2 m - LSB, beta times it to 1 m - LSB */
    frac_corner_init(&c, &p, 0u);
    c.r = INT32_MIN;
    assert_true((corner_once(&c, &p, FRAC_MODE_CONSTANT_GAINS, INT32_MAX, 0, 0, &out) & FRAC_STATUS_SATURATED) != 0u);
    assert_int_equal(c.r, -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_input_from_raw_within_0p62_lsb_for_every_int16),
        cmocka_unit_test(test_force_to_raw_rounds_half_up_and_clamps),
        cmocka_unit_test(test_fast_variants_match_their_exact_references),
        cmocka_unit_test(test_fam_lookup_exact_at_every_node),
        cmocka_unit_test(test_fam_lookup_interpolates_exactly_between_nodes),
        cmocka_unit_test(test_fam_lookup_clamps_at_both_ends),
        cmocka_unit_test(test_schedule_input_saturated_division_rule),
        cmocka_unit_test(test_divlu_matches_64bit_division),
        cmocka_unit_test(test_ratio_q30_error_at_most_half_lsb_plus_truncation),
        cmocka_unit_test(test_norm3_fast_against_exact),
        cmocka_unit_test(test_exp_neg_fast_every_input_within_4_lsb),
        cmocka_unit_test(test_zero_input_gives_zero_force_and_no_adaptation),
        cmocka_unit_test(test_passive_mode_outputs_zero_filters_run_adaptation_frozen),
        cmocka_unit_test(test_force_saturates_at_4000_n_with_flag),
        cmocka_unit_test(test_three_control_steps_match_hand_and_float_reference),
        cmocka_unit_test(test_rho_d_follows_eq13_as_s_grows),
        cmocka_unit_test(test_reset_adaptation_keeps_filters),
        cmocka_unit_test(test_bad_params_and_bad_mode_are_refused),
        cmocka_unit_test(test_extreme_raw_inputs_for_many_steps),
        cmocka_unit_test(test_extreme_raw_inputs_for_many_steps_default_calibration),
        cmocka_unit_test(test_int32_extreme_inputs_saturate_with_flags),
        cmocka_unit_test(test_params_check_each_condition_at_its_bound),
        cmocka_unit_test(test_corner_index_out_of_range_selects_corner_0),
        cmocka_unit_test(test_refused_params_reset_and_clear_keep_bad_params),
        cmocka_unit_test(test_leakage_decays_rho_hat_exactly),
        cmocka_unit_test(test_rho_hat_projection_at_both_bounds),
        cmocka_unit_test(test_s_clamp_at_s_max),
        cmocka_unit_test(test_delta_plus_x_tilde_saturates_with_flag),
        cmocka_unit_test(test_damping_split_filter_and_f_c_zero),
        cmocka_unit_test(test_damping_split_difference_saturates_with_flag),
        cmocka_unit_test(test_reference_filter_r_saturates_with_flag),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
