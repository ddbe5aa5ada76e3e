/*
 * port_host.c - host twin of the target port: stdout instead of semihosting,
 * exit() instead of SYS_EXIT_EXTENDED, and no cost measurement (the measured
 * functions are still called the same number of times, so any state they
 * change evolves exactly as on target).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frac_cost.h"
#include "frac_cm_port.h"

static char s_args[256];

void frac_cm_port_init(int argc, char **argv)
{
    size_t used = 0u;
    int i;
    for (i = 1; i < argc; ++i) {
        size_t n = strlen(argv[i]);
        if (used + n + 2u > sizeof s_args) {
            break;
        }
        if (used > 0u) {
            s_args[used++] = ' ';
        }
        memcpy(&s_args[used], argv[i], n);
        used += n;
    }
    s_args[used] = '\0';
}

const char *frac_cm_port_cmdline(void)
{
    return s_args;
}

void frac_cm_port_write(const char *s, size_t n)
{
    (void)fwrite(s, 1, n, stdout);
}

void frac_cm_port_flush(void)
{
    (void)fflush(stdout);
}

void frac_cm_port_exit(int status)
{
    frac_cm_port_flush();
    exit(status);
}

const char *frac_cm_port_name(void)
{
    return "host";
}

int frac_cost_available(void)
{
    return 0;
}

void frac_cost_init(void)
{
}

uint64_t frac_cost_ticks(void)
{
    return 0u;
}

uint64_t frac_cost_ticks_to_instr(uint64_t ticks)
{
    return ticks;
}

frac_cost_result_t frac_cost_measure(frac_cost_fn fn, void *ctx, uint32_t reps)
{
    frac_cost_result_t r;
    uint32_t i;
    if (reps == 0u) {
        reps = 1u;
    }
    for (i = 0; i < reps; ++i) {
        fn(ctx);
    }
    r.total_instr = 0u;
    r.per_call = 0u;
    r.reps = reps;
    return r;
}

uint32_t frac_stack_measure(frac_cost_fn fn, void *ctx)
{
    fn(ctx);
    return 0u;
}

/* Never called on the host (the runner only uses them when
 * frac_cost_available()); defined so that suites link unchanged. */
void frac_cost_empty(void *ctx)
{
    (void)ctx;
}

void frac_cost_loop(void *n_as_pointer)
{
    (void)n_as_pointer;
}
