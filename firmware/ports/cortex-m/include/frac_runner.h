/*
 * frac_runner.h - test-runner skeleton shared by the target image and its host twin.
 *
 * A suite provides a table of cases; frac_runner.c supplies main(). Output is
 * one record per line, integers in decimal, single spaces:
 *
 *   # <free text>                      header/comment (ignored by comparisons)
 *   T <case>                           start of a case
 *   V <index> <v0> <v1> ...            one output vector (compared bit for bit)
 *   E <case> <line> <message>          failed check
 *   C <label> <per_call> <total> <reps> instruction cost     (target only)
 *   S <label> <bytes>                  measured peak stack   (target only)
 *   K <n> <expected> <measured>        counter self-check    (target only)
 *   R <passed_cases> <failed_cases>    summary, last line
 *
 * Arguments (target: run-qemu.sh -a "ARGS", host: argv) select cases by name;
 * a trailing '*' matches a prefix. Without arguments every case runs except
 * those flagged FRAC_CASE_EXPLICIT.
 *
 * T, V, E and R lines must be identical between host and target; the others
 * are platform measurements and are filtered out by tests/target/compare-host-target.sh.
 */
#ifndef FRAC_RUNNER_H
#define FRAC_RUNNER_H

#include <stddef.h>
#include <stdint.h>

#include "frac_cost.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct frac_case {
    const char *name;
    void (*run)(void);
    unsigned flags; /* FRAC_CASE_* */
} frac_case_t;

/* Run this case only when named on the command line. */
#define FRAC_CASE_EXPLICIT 1u

/* Provided by the suite (one per test image). */
extern const char frac_suite_name[];
extern const frac_case_t frac_suite_cases[];
extern const size_t frac_suite_count;

/* Output primitives (platform independent formatting). */
void frac_out_str(const char *s);
void frac_out_i64(int64_t v);
void frac_out_u64(uint64_t v);
void frac_out_eol(void);

/* "V <index> <v0> ..." */
void frac_emit_i32(uint32_t index, const int32_t *v, size_t n);
void frac_emit_i64(uint32_t index, const int64_t *v, size_t n);

/* Measure and print "C ..." (target) / just run fn reps times (host). */
frac_cost_result_t frac_report_cost(const char *label, frac_cost_fn fn, void *ctx, uint32_t reps);

/* Measure and print "S ..." (target) / just run fn once (host). */
uint32_t frac_report_stack(const char *label, frac_cost_fn fn, void *ctx);

/* Checks: a failed check prints an E line and marks the current case failed. */
void frac_check_fail(int line, const char *msg);

/* Sort v[0..n) ascending in place (Shell sort, no allocation): median/percentiles of cost samples. */
void frac_sort_u16(uint16_t *v, uint32_t n);

/* One cost line "C <what>.<case>.<stat> <per_call> <total> <reps>" (parsed by bench_target.py). */
void frac_out_cost_line(const char *what, const char *case_name, const char *stat, uint64_t per_call,
                        uint64_t total, uint64_t reps);

/* Sort the n per-call samples and print their min, median, max and mean (of total over n) lines. */
void frac_out_cost_stats(const char *what, const char *case_name, uint16_t *samples, uint32_t n, uint64_t total);
#define FRAC_CHECK(cond) \
    do { if (!(cond)) { frac_check_fail(__LINE__, #cond); } } while (0)
#define FRAC_CHECK_EQ(a, b) \
    do { if ((int64_t)(a) != (int64_t)(b)) { frac_check_fail(__LINE__, #a " == " #b); } } while (0)

/* Deterministic generator shared by host and target (xorshift32, seed != 0). */
typedef struct frac_rng { uint32_t s; } frac_rng_t;
uint32_t frac_rng_next(frac_rng_t *r);
/* Uniform-ish in [lo, hi] (hi >= lo), via 64-bit multiply, no division. */
int32_t frac_rng_range(frac_rng_t *r, int32_t lo, int32_t hi);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_RUNNER_H */
