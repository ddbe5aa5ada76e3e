/*
 * port_target.c - frac_cm_port_* (include/frac_cm_port.h) on a bare-metal Cortex-M under QEMU:
 * output through semihosting SYS_WRITE to the host's stdout (":tt"),
 * exit status through SYS_EXIT_EXTENDED.
 *
 * Exit status convention: 0 all passed, 1 a check failed, 2 fault or
 * unexpected exception (an "F ..." line is printed first).
 */
#include "frac_cm_port.h"

#include "frac_semihost.h"

#ifndef FRAC_PORT_CPU_NAME
#define FRAC_PORT_CPU_NAME "cortex-m"
#endif
#ifndef FRAC_PORT_BOARD_NAME
#define FRAC_PORT_BOARD_NAME "qemu"
#endif

#define FRAC_PORT_BUF 256u

static char s_buf[FRAC_PORT_BUF + 1u]; /* +1 for the SYS_WRITE0 fallback NUL */
static size_t s_len;
static int32_t s_stdout = -1;

static char s_cmdline[256];
static const char *s_args = "";

void frac_cm_port_init(int argc, char **argv)
{
    const char *p;
    (void)argc;
    (void)argv;
    s_len = 0u;
    s_stdout = frac_semi_open_tt(4u); /* "w": stdout */
    /* QEMU: "<image path> <-append text>"; drop the program name. */
    if (frac_semi_get_cmdline(s_cmdline, sizeof s_cmdline) == 0) {
        p = s_cmdline;
        while (*p != '\0' && *p != ' ') {
            ++p;
        }
        while (*p == ' ') {
            ++p;
        }
        s_args = p;
    }
}

const char *frac_cm_port_cmdline(void)
{
    return s_args;
}

void frac_cm_port_flush(void)
{
    if (s_len == 0u) {
        return;
    }
    if (s_stdout >= 0) {
        (void)frac_semi_write(s_stdout, s_buf, s_len);
    } else {
        s_buf[s_len] = '\0';
        (void)frac_semi_call(FRAC_SEMI_SYS_WRITE0, s_buf);
    }
    s_len = 0u;
}

void frac_cm_port_write(const char *s, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        s_buf[s_len++] = s[i];
        if (s[i] == '\n' || s_len == FRAC_PORT_BUF) {
            frac_cm_port_flush();
        }
    }
}

void frac_cm_port_exit(int status)
{
    frac_cm_port_flush();
    frac_semi_exit(status);
}

const char *frac_cm_port_name(void)
{
    return FRAC_PORT_CPU_NAME "/" FRAC_PORT_BOARD_NAME;
}

/* ---- fault reporting ---------------------------------------------------- */

static void put_hex(uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    char b[11];
    int i;
    b[0] = '0';
    b[1] = 'x';
    for (i = 0; i < 8; ++i) {
        b[2 + i] = digits[(v >> (28 - 4 * i)) & 0xFu];
    }
    b[10] = ' ';
    frac_cm_port_write(b, sizeof b);
}

void frac_fault_report(const uint32_t *frame, uint32_t exc_return);

/* "F <ipsr> <pc> <lr> <xpsr> <exc_return> [<cfsr> <hfsr>]" then exit 2. */
void frac_fault_report(const uint32_t *frame, uint32_t exc_return)
{
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    frac_cm_port_write("\nF ", 3);
    put_hex(ipsr);
    put_hex(frame[6]); /* stacked PC */
    put_hex(frame[5]); /* stacked LR */
    put_hex(frame[7]); /* stacked xPSR */
    put_hex(exc_return);
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__)
    put_hex(*(volatile uint32_t *)0xE000ED28u); /* CFSR */
    put_hex(*(volatile uint32_t *)0xE000ED2Cu); /* HFSR */
#endif
    frac_cm_port_write("\n", 1);
    frac_cm_port_exit(2);
}
