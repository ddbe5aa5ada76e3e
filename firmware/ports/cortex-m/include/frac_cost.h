/*
 * frac_cost.h - execution-cost and stack measurement helpers.
 *
 * On target (QEMU run with -icount shift=S) the SysTick counter, clocked by the
 * CPU clock (CLKSOURCE=1), advances with virtual time, and virtual time advances
 * by 2^S ns per executed instruction. So
 *
 *     instructions = ticks * (1e9 / SYSTICK_HZ) / 2^S
 *
 * which is 5 instructions per tick on mps2-an386 (25 MHz) with S = 3.
 * The 24-bit counter wraps; the SysTick interrupt counts wraps so that
 * frac_cost_ticks() is a monotonic 64-bit count.
 *
 * On the host these functions still call the measured function (so that any
 * state it changes evolves identically) but measure nothing.
 */
#ifndef FRAC_COST_H
#define FRAC_COST_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef void (*frac_cost_fn)(void *ctx);

typedef struct frac_cost_result {
    uint64_t total_instr;   /* net instructions over all repetitions */
    uint32_t per_call;      /* total_instr / reps, rounded to nearest */
    uint32_t reps;
} frac_cost_result_t;

/* 1 if instruction counts are available on this platform. */
int frac_cost_available(void);

/* Start the counter (idempotent). */
void frac_cost_init(void);

/* Monotonic tick count since frac_cost_init(). */
uint64_t frac_cost_ticks(void);

/* Convert a tick difference to instructions (rounded). */
uint64_t frac_cost_ticks_to_instr(uint64_t ticks);

/*
 * Instructions executed by `reps` calls fn(ctx), net of the same loop calling
 * an empty function (frac_cost_empty, one `bx lr`). So the result counts the
 * instructions of fn beyond a bare return, including fn's own prologue,
 * argument unpacking and epilogue. Resolution: +-2 ticks per measurement
 * (+-10 instructions at 5 instructions/tick), divided by reps.
 */
frac_cost_result_t frac_cost_measure(frac_cost_fn fn, void *ctx, uint32_t reps);

/* Peak stack bytes used by one call fn(ctx) (paint-and-scan), 0 on host. */
uint32_t frac_stack_measure(frac_cost_fn fn, void *ctx);

/* Assembly helpers with exactly known instruction counts (target only). */
void frac_cost_empty(void *ctx);          /* 1 instruction: bx lr               */
void frac_cost_loop(void *n_as_pointer);  /* 2n+1 instructions, n >= 1           */

#ifdef __cplusplus
}
#endif

#endif /* FRAC_COST_H */
