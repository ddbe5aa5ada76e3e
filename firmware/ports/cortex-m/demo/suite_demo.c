/*
 * suite_demo.c - demo suite for the test harness, on the stand-in math.
 * A real suite has the same shape: cases that emit V lines from deterministic
 * inputs (compared with the host twin) and cost/stack reports (target only).
 */
#include "frac_runner.h"
#include "standin.h"

#define MAC_MAX 64u

static int16_t s_a[MAC_MAX];
static int16_t s_b[MAC_MAX];

static void case_mac_q15(void)
{
    frac_rng_t rng = { 0x1234567u };
    uint32_t k, i;
    for (k = 0; k < 16u; ++k) {
        int32_t out[2];
        uint32_t n = (uint32_t)frac_rng_range(&rng, 1, (int32_t)MAC_MAX);
        for (i = 0; i < n; ++i) {
            s_a[i] = (int16_t)frac_rng_range(&rng, INT16_MIN, INT16_MAX);
            s_b[i] = (int16_t)frac_rng_range(&rng, INT16_MIN, INT16_MAX);
        }
        out[0] = (int32_t)n;
        out[1] = standin_mac_q15(s_a, s_b, n);
        frac_emit_i32(k, out, 2);
    }
    /* Known values: 0.5 * 0.5 = 0.25 (Q15 16384^2 -> 8192). */
    s_a[0] = 16384;
    s_b[0] = 16384;
    FRAC_CHECK_EQ(standin_mac_q15(s_a, s_b, 1u), 8192);
    for (i = 0; i < MAC_MAX; ++i) {
        s_a[i] = INT16_MIN;
        s_b[i] = INT16_MIN;
    }
    FRAC_CHECK_EQ(standin_mac_q15(s_a, s_b, MAC_MAX), 64 * 32768);
}

static const int32_t k_edges[] = { 0, 1, -1, 2, -2, 65536, -65536, 46341, -46341,
                                   INT32_MAX, INT32_MIN, INT32_MIN + 1, 0x7FFF, -0x8000 };
#define N_EDGES (sizeof k_edges / sizeof k_edges[0])

typedef int64_t (*binop_fn)(int32_t a, int32_t b);

static int64_t op_mul64(int32_t a, int32_t b)
{
    return standin_mul64(a, b);
}

static int64_t op_mul_q16(int32_t a, int32_t b)
{
    return standin_mul_q16(a, b);
}

static int64_t op_div_q16(int32_t a, int32_t b)
{
    return standin_div_q16(a, b);
}

/* Edge x edge, then random pairs: V <i> <a> <b> <result>. */
static void emit_binop(binop_fn op, uint32_t seed, uint32_t n_random)
{
    frac_rng_t rng = { seed };
    uint32_t idx = 0u, i, j;
    int64_t v[3];
    for (i = 0; i < N_EDGES; ++i) {
        for (j = 0; j < N_EDGES; ++j) {
            v[0] = k_edges[i];
            v[1] = k_edges[j];
            v[2] = op(k_edges[i], k_edges[j]);
            frac_emit_i64(idx++, v, 3);
        }
    }
    for (i = 0; i < n_random; ++i) {
        int32_t a = (int32_t)frac_rng_next(&rng);
        int32_t b = (int32_t)frac_rng_next(&rng) >> (frac_rng_next(&rng) & 31u);
        v[0] = a;
        v[1] = b;
        v[2] = op(a, b);
        frac_emit_i64(idx++, v, 3);
    }
}

static void case_mul64(void)
{
    emit_binop(op_mul64, 0xC0FFEEu, 32u);
    FRAC_CHECK_EQ(standin_mul64(INT32_MIN, INT32_MIN), (int64_t)1 << 62);
}

static void case_mul_q16(void)
{
    emit_binop(op_mul_q16, 0xBEEFu, 32u);
    FRAC_CHECK_EQ(standin_mul_q16(3 << 15, 2 << 16), 3 << 16); /* 1.5 * 2 = 3 */
    FRAC_CHECK_EQ(standin_mul_q16(INT32_MAX, INT32_MAX), INT32_MAX);
}

static void case_div_q16(void)
{
    emit_binop(op_div_q16, 0xD1Fu, 32u);
    FRAC_CHECK_EQ(standin_div_q16(3 << 16, 2 << 16), 3 << 15); /* 3 / 2 = 1.5 */
    FRAC_CHECK_EQ(standin_div_q16(1, 0), INT32_MAX);
}

/* ---- cost and stack (target only; on the host the calls just run) ------- */

typedef struct {
    uint32_t n;
    int32_t a, b;
    volatile int64_t sink;
} cost_ctx_t;

static void cost_mac(void *p)
{
    cost_ctx_t *c = (cost_ctx_t *)p;
    c->sink = standin_mac_q15(s_a, s_b, c->n);
}

static void cost_mul64(void *p)
{
    cost_ctx_t *c = (cost_ctx_t *)p;
    c->sink = standin_mul64(c->a, c->b);
}

static void cost_mul_q16(void *p)
{
    cost_ctx_t *c = (cost_ctx_t *)p;
    c->sink = standin_mul_q16(c->a, c->b);
}

static void cost_div_q16(void *p)
{
    cost_ctx_t *c = (cost_ctx_t *)p;
    c->sink = standin_div_q16(c->a, c->b);
}

static void case_cost(void)
{
    cost_ctx_t c;
    frac_cost_result_t r1, r16, r64;
    c.a = 123456789;
    c.b = -98765;
    c.sink = 0;

    c.n = 1u;
    r1 = frac_report_cost("mac_q15_n1", cost_mac, &c, 100u);
    c.n = 16u;
    r16 = frac_report_cost("mac_q15_n16", cost_mac, &c, 100u);
    c.n = 64u;
    r64 = frac_report_cost("mac_q15_n64", cost_mac, &c, 100u);
    (void)frac_report_cost("mul64", cost_mul64, &c, 100u);
    (void)frac_report_cost("mul_q16", cost_mul_q16, &c, 100u);
    (void)frac_report_cost("div_q16", cost_div_q16, &c, 100u);
    (void)frac_report_stack("mac_q15_n64", cost_mac, &c);
    (void)frac_report_stack("mul64", cost_mul64, &c);
    (void)frac_report_stack("div_q16", cost_div_q16, &c);

    if (frac_cost_available()) {
        /* The loop body is a fixed number of instructions per element, so
         * (cost(64) - cost(16)) / 48 == (cost(16) - cost(1)) / 15 up to the
         * counter resolution (+-2 ticks per measurement, 4 measurements). */
        int64_t d_hi = (int64_t)(r64.total_instr - r16.total_instr); /* 48 elements x 100 */
        int64_t d_lo = (int64_t)(r16.total_instr - r1.total_instr);  /* 15 elements x 100 */
        int64_t err = d_hi * 15 - d_lo * 48;
        int64_t tol = (int64_t)(4u * frac_cost_ticks_to_instr(2u) + 4u) * (15 + 48);
        FRAC_CHECK(err <= tol && err >= -tol);
    }
}

const char frac_suite_name[] = "demo-standin";
const frac_case_t frac_suite_cases[] = {
    { "mac_q15", case_mac_q15, 0u },
    { "mul64", case_mul64, 0u },
    { "mul_q16", case_mul_q16, 0u },
    { "div_q16", case_div_q16, 0u },
    { "cost", case_cost, 0u },
};
const size_t frac_suite_count = sizeof frac_suite_cases / sizeof frac_suite_cases[0];
