/*
 * systick_cost.c - instruction counter from SysTick under QEMU -icount,
 * and a paint-and-scan stack meter.
 *
 * Board constants (set by CMake from the QEMU machine):
 *   FRAC_SYSTICK_HZ     CPU clock seen by SysTick with CLKSOURCE=1
 *                       (mps2-an386: 25 MHz, microbit: 16 MHz)
 *   FRAC_ICOUNT_SHIFT   the S of qemu-system-arm -icount shift=S
 * One instruction = 2^S ns of virtual time; one tick = 1e9/HZ ns.
 */
#include "frac_cost.h"

#ifndef FRAC_SYSTICK_HZ
#define FRAC_SYSTICK_HZ 25000000u
#endif
#ifndef FRAC_ICOUNT_SHIFT
#define FRAC_ICOUNT_SHIFT 3
#endif

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)

#define SYST_CSR_ENABLE    (1u << 0)
#define SYST_CSR_TICKINT   (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2)
#define SCB_ICSR_PENDSTSET (1u << 26)
#define SYST_MAX           0x00FFFFFFu

static volatile uint32_t s_wraps;

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    s_wraps = s_wraps + 1u;
}

int frac_cost_available(void)
{
    return 1;
}

void frac_cost_init(void)
{
    if ((SYST_CSR & SYST_CSR_ENABLE) != 0u) {
        return;
    }
    s_wraps = 0u;
    SYST_RVR = SYST_MAX;
    SYST_CVR = 0u; /* any write clears the counter; it reloads on the next tick */
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
    __asm__ volatile("cpsie i" ::: "memory");
}

static uint32_t irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}

static void irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}

uint64_t frac_cost_ticks(void)
{
    uint32_t key = irq_save();
    uint32_t w = s_wraps;
    uint32_t v = SYST_CVR;
    if ((SCB_ICSR & SCB_ICSR_PENDSTSET) != 0u) {
        /* Wrapped (before or after reading v) but the handler has not run:
         * count the wrap and re-read, the counter is now surely past it. */
        w += 1u;
        v = SYST_CVR;
    }
    irq_restore(key);
    return ((uint64_t)w << 24) + (uint64_t)(SYST_MAX - v);
}

uint64_t frac_cost_ticks_to_instr(uint64_t ticks)
{
    const uint64_t den = (uint64_t)FRAC_SYSTICK_HZ << FRAC_ICOUNT_SHIFT;
    return (ticks * 1000000000u + den / 2u) / den;
}

/* One timed loop. noinline + volatile callee so that the loop around the
 * measured function and around frac_cost_empty is the same machine code. */
__attribute__((noinline)) static uint64_t timed_loop(frac_cost_fn fn, void *ctx, uint32_t reps)
{
    frac_cost_fn volatile callee = fn;
    uint64_t t0, t1;
    uint32_t i;
    t0 = frac_cost_ticks();
    for (i = 0; i < reps; ++i) {
        callee(ctx);
    }
    t1 = frac_cost_ticks();
    return t1 - t0;
}

frac_cost_result_t frac_cost_measure(frac_cost_fn fn, void *ctx, uint32_t reps)
{
    frac_cost_result_t r;
    uint64_t t_fn, t_empty, net;
    if (reps == 0u) {
        reps = 1u;
    }
    frac_cost_init();
    t_fn = timed_loop(fn, ctx, reps);
    t_empty = timed_loop(frac_cost_empty, ctx, reps);
    net = t_fn > t_empty ? t_fn - t_empty : 0u;
    r.total_instr = frac_cost_ticks_to_instr(net);
    r.reps = reps;
    r.per_call = (uint32_t)((r.total_instr + reps / 2u) / reps);
    return r;
}

/* ---- stack meter ---------------------------------------------------------- */

extern uint32_t __stack_limit__[];

#define FRAC_STACK_PAINT 0xC5A5C5A5u
#define FRAC_STACK_GUARD_WORDS 8u   /* never painted/used: bottom guard */

__attribute__((noinline)) static uint32_t stack_probe(frac_cost_fn fn, void *ctx)
{
    uintptr_t sp;
    volatile uint32_t *p;
    volatile uint32_t *lo = (volatile uint32_t *)(__stack_limit__ + FRAC_STACK_GUARD_WORDS);
    volatile uint32_t *hi;
    uint32_t key;
    frac_cost_fn volatile callee = fn;

    /* Interrupts off from painting to scanning: an exception frame would
     * otherwise land in the painted area and be counted. */
    key = irq_save();
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    hi = (volatile uint32_t *)sp;
    /* volatile stores: must not become a memset call (it would paint its own frame) */
    for (p = lo; p < hi; ++p) {
        *p = FRAC_STACK_PAINT;
    }
    callee(ctx);
    irq_restore(key);
    for (p = lo; p < hi && *p == FRAC_STACK_PAINT; ++p) {
    }
    if (p == lo) {
        return 0xFFFFFFFFu; /* reached the guard: stack overflowed the paint */
    }
    return (uint32_t)(sp - (uintptr_t)p);
}

uint32_t frac_stack_measure(frac_cost_fn fn, void *ctx)
{
    return stack_probe(fn, ctx);
}
