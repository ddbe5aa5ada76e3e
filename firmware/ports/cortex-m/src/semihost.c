/* semihost.c - ARM semihosting calls used by the FRAC target port. */
#include "frac_semihost.h"

uint32_t frac_semi_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

int32_t frac_semi_open_tt(uint32_t mode)
{
    static const char name[] = ":tt";
    uint32_t block[3];
    block[0] = (uint32_t)(uintptr_t)name;
    block[1] = mode;
    block[2] = (uint32_t)(sizeof name - 1u);
    return (int32_t)frac_semi_call(FRAC_SEMI_SYS_OPEN, block);
}

uint32_t frac_semi_write(int32_t handle, const void *buf, size_t n)
{
    uint32_t block[3];
    block[0] = (uint32_t)handle;
    block[1] = (uint32_t)(uintptr_t)buf;
    block[2] = (uint32_t)n;
    return frac_semi_call(FRAC_SEMI_SYS_WRITE, block);
}

int frac_semi_get_cmdline(char *buf, size_t len)
{
    uint32_t block[2];
    if (len == 0u) {
        return -1;
    }
    buf[0] = '\0';
    block[0] = (uint32_t)(uintptr_t)buf;
    block[1] = (uint32_t)len;
    if (frac_semi_call(FRAC_SEMI_SYS_GET_CMDLINE, block) != 0u) {
        buf[0] = '\0';
        return -1;
    }
    buf[len - 1u] = '\0';
    return 0;
}

void frac_semi_exit(int code)
{
    uint32_t block[2];
    block[0] = FRAC_SEMI_ADP_STOPPED_APPLICATION_EXIT;
    block[1] = (uint32_t)code;
    (void)frac_semi_call(FRAC_SEMI_SYS_EXIT_EXTENDED, block);
    /* Not supported by the debugger/emulator: plain SYS_EXIT, 32-bit form
     * (the reason code is passed in r1 directly, status is 0 or 1). */
    (void)frac_semi_call(FRAC_SEMI_SYS_EXIT,
                         (const void *)(uintptr_t)(code == 0 ? FRAC_SEMI_ADP_STOPPED_APPLICATION_EXIT
                                                             : FRAC_SEMI_ADP_STOPPED_RUNTIME_ERROR));
    for (;;) {
        __asm__ volatile("bkpt 0x00");
    }
}
