/*
 * frac_semihost.h - minimal ARM semihosting glue (bkpt 0xab, Thumb/M-profile).
 * Operation numbers and the exit reason are from the Arm "Semihosting for
 * AArch32 and AArch64" specification.
 */
#ifndef FRAC_SEMIHOST_H
#define FRAC_SEMIHOST_H

#include <stddef.h>
#include <stdint.h>

#define FRAC_SEMI_SYS_OPEN          0x01u
#define FRAC_SEMI_SYS_WRITEC        0x03u
#define FRAC_SEMI_SYS_WRITE0        0x04u
#define FRAC_SEMI_SYS_WRITE         0x05u
#define FRAC_SEMI_SYS_GET_CMDLINE   0x15u
#define FRAC_SEMI_SYS_EXIT          0x18u
#define FRAC_SEMI_SYS_EXIT_EXTENDED 0x20u

#define FRAC_SEMI_ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define FRAC_SEMI_ADP_STOPPED_RUNTIME_ERROR    0x20023u

/* Raw call: r0 = op, r1 = arg; returns r0. */
uint32_t frac_semi_call(uint32_t op, const void *arg);

/* Open the host console (":tt"); mode 4 = "w" (stdout), 8 = "a" (stderr). */
int32_t frac_semi_open_tt(uint32_t mode);

/* SYS_WRITE: returns number of bytes NOT written (0 on success). */
uint32_t frac_semi_write(int32_t handle, const void *buf, size_t n);

/* SYS_GET_CMDLINE into buf (NUL-terminated); returns 0 on success. */
int frac_semi_get_cmdline(char *buf, size_t len);

/* SYS_EXIT_EXTENDED with ADP_Stopped_ApplicationExit and `code`; falls back to
 * SYS_EXIT (status 0 or 1) on hosts without the extension. Never returns. */
void frac_semi_exit(int code) __attribute__((noreturn));

#endif /* FRAC_SEMIHOST_H */
