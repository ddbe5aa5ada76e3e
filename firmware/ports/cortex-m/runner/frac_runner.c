/*
 * frac_runner.c - main() of a FRAC test image, identical for target and host.
 *
 * Formatting is done here with integer arithmetic only (no printf, no float),
 * so host and target produce the same bytes for the same values.
 */
#include "frac_runner.h"

#include "frac_cm_port.h"

static const char *s_case_name = "-";
static int s_case_failed;

void frac_out_str(const char *s)
{
    size_t n = 0;
    while (s[n] != '\0') {
        ++n;
    }
    frac_cm_port_write(s, n);
}

void frac_out_u64(uint64_t v)
{
    char buf[24];
    size_t i = sizeof buf;
    do {
        uint64_t q = v / 10u;
        buf[--i] = (char)('0' + (int)(v - q * 10u));
        v = q;
    } while (v != 0u);
    frac_cm_port_write(&buf[i], sizeof buf - i);
}

void frac_out_i64(int64_t v)
{
    if (v < 0) {
        frac_cm_port_write("-", 1);
        /* Negate in unsigned arithmetic: well defined for INT64_MIN too. */
        frac_out_u64(0u - (uint64_t)v);
    } else {
        frac_out_u64((uint64_t)v);
    }
}

void frac_out_eol(void)
{
    frac_cm_port_write("\n", 1);
}

static void out_sp(void)
{
    frac_cm_port_write(" ", 1);
}

void frac_emit_i32(uint32_t index, const int32_t *v, size_t n)
{
    size_t k;
    frac_out_str("V ");
    frac_out_u64(index);
    for (k = 0; k < n; ++k) {
        out_sp();
        frac_out_i64(v[k]);
    }
    frac_out_eol();
}

void frac_emit_i64(uint32_t index, const int64_t *v, size_t n)
{
    size_t k;
    frac_out_str("V ");
    frac_out_u64(index);
    for (k = 0; k < n; ++k) {
        out_sp();
        frac_out_i64(v[k]);
    }
    frac_out_eol();
}

frac_cost_result_t frac_report_cost(const char *label, frac_cost_fn fn, void *ctx, uint32_t reps)
{
    frac_cost_result_t r = frac_cost_measure(fn, ctx, reps);
    if (frac_cost_available()) {
        frac_out_str("C ");
        frac_out_str(label);
        out_sp();
        frac_out_u64(r.per_call);
        out_sp();
        frac_out_u64(r.total_instr);
        out_sp();
        frac_out_u64(r.reps);
        frac_out_eol();
    }
    return r;
}

uint32_t frac_report_stack(const char *label, frac_cost_fn fn, void *ctx)
{
    uint32_t bytes = frac_stack_measure(fn, ctx);
    if (frac_cost_available()) {
        frac_out_str("S ");
        frac_out_str(label);
        out_sp();
        frac_out_u64(bytes);
        frac_out_eol();
    }
    return bytes;
}

void frac_check_fail(int line, const char *msg)
{
    s_case_failed = 1;
    frac_out_str("E ");
    frac_out_str(s_case_name);
    out_sp();
    frac_out_i64(line);
    out_sp();
    frac_out_str(msg);
    frac_out_eol();
}

uint32_t frac_rng_next(frac_rng_t *r)
{
    uint32_t x = r->s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    r->s = x;
    return x;
}

int32_t frac_rng_range(frac_rng_t *r, int32_t lo, int32_t hi)
{
    uint64_t span = (uint64_t)((int64_t)hi - (int64_t)lo) + 1u; /* 1 .. 2^32 */
    uint64_t off = ((uint64_t)frac_rng_next(r) * span) >> 32;
    return (int32_t)((int64_t)lo + (int64_t)off);
}

/*
 * Target-only self-check of the instruction counter on loops with a known
 * count (frac_cost_loop: 2 instructions per iteration). Prints K lines.
 */
static int counter_self_check(void)
{
    static const uint32_t ns[] = { 1u, 10u, 1000u, 100000u };
    static const uint32_t reps[] = { 100u, 10u, 1u, 1u };
    int ok = 1;
    size_t i;
    uint64_t tol = frac_cost_ticks_to_instr(2u) + 1u;

    for (i = 0; i < sizeof ns / sizeof ns[0]; ++i) {
        frac_cost_result_t r = frac_cost_measure(frac_cost_loop, (void *)(uintptr_t)ns[i], reps[i]);
        uint64_t expect = 2u * (uint64_t)ns[i] * reps[i];
        uint64_t diff = r.total_instr > expect ? r.total_instr - expect : expect - r.total_instr;
        frac_out_str("K ");
        frac_out_u64(ns[i]);
        out_sp();
        frac_out_u64(expect);
        out_sp();
        frac_out_u64(r.total_instr);
        frac_out_eol();
        if (diff > tol) {
            ok = 0;
        }
    }
    if (!ok) {
        frac_out_str("# counter self-check FAILED (wrong -icount shift or SysTick clock?)\n");
    }
    return ok;
}

/* Does `name` match one of the space-separated patterns in `args`? */
static int selected(const char *name, const char *args)
{
    const char *p = args;
    while (*p != '\0') {
        size_t n = 0, k = 0;
        int prefix = 0;
        while (p[n] != '\0' && p[n] != ' ') {
            ++n;
        }
        if (n > 0 && p[n - 1] == '*') {
            prefix = 1;
        }
        while (k < n - (size_t)prefix && name[k] != '\0' && name[k] == p[k]) {
            ++k;
        }
        if (n > 0 && k == n - (size_t)prefix && (prefix || name[k] == '\0')) {
            return 1;
        }
        p += n;
        while (*p == ' ') {
            ++p;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    size_t i;
    uint32_t passed = 0u, failed = 0u;
    int cal_ok = 1;
    const char *args;

    frac_cm_port_init(argc, argv);
    args = frac_cm_port_cmdline();
    frac_out_str("# frac-runner suite=");
    frac_out_str(frac_suite_name);
    frac_out_str(" platform=");
    frac_out_str(frac_cm_port_name());
    frac_out_eol();

    if (frac_cost_available()) {
        frac_cost_init();
        cal_ok = counter_self_check();
    }

    for (i = 0; i < frac_suite_count; ++i) {
        if (args[0] != '\0' ? !selected(frac_suite_cases[i].name, args)
                             : (frac_suite_cases[i].flags & FRAC_CASE_EXPLICIT) != 0u) {
            continue;
        }
        s_case_name = frac_suite_cases[i].name;
        s_case_failed = 0;
        frac_out_str("T ");
        frac_out_str(s_case_name);
        frac_out_eol();
        frac_suite_cases[i].run();
        if (s_case_failed) {
            ++failed;
        } else {
            ++passed;
        }
    }

    frac_out_str("R ");
    frac_out_u64(passed);
    out_sp();
    frac_out_u64(failed);
    frac_out_eol();
    frac_cm_port_exit((failed == 0u && cal_ok) ? 0 : 1);
}

void frac_sort_u16(uint16_t *v, uint32_t n)
{
    static const uint32_t gaps[] = { 701u, 301u, 132u, 57u, 23u, 10u, 4u, 1u };
    uint32_t g, i, j;
    for (g = 0u; g < sizeof gaps / sizeof gaps[0]; ++g) {
        const uint32_t gap = gaps[g];
        for (i = gap; i < n; ++i) {
            const uint16_t t = v[i];
            for (j = i; j >= gap && v[j - gap] > t; j -= gap) {
                v[j] = v[j - gap];
            }
            v[j] = t;
        }
    }
}

void frac_out_cost_line(const char *what, const char *case_name, const char *stat, uint64_t per_call,
                          uint64_t total, uint64_t reps)
{
    frac_out_str("C ");
    frac_out_str(what);
    frac_out_str(".");
    frac_out_str(case_name);
    frac_out_str(".");
    frac_out_str(stat);
    frac_out_str(" ");
    frac_out_u64(per_call);
    frac_out_str(" ");
    frac_out_u64(total);
    frac_out_str(" ");
    frac_out_u64(reps);
    frac_out_eol();
}

void frac_out_cost_stats(const char *what, const char *case_name, uint16_t *samples, uint32_t n, uint64_t total)
{
    if (n == 0u) {
        return;
    }
    frac_sort_u16(samples, n);
    frac_out_cost_line(what, case_name, "min", samples[0], samples[0], 1u);
    frac_out_cost_line(what, case_name, "median", samples[n / 2u], samples[n / 2u], 1u);
    frac_out_cost_line(what, case_name, "max", samples[n - 1u], samples[n - 1u], 1u);
    frac_out_cost_line(what, case_name, "mean", (total + n / 2u) / n, total, n);
}
