/*
 * frac_cm_port.h - the few services a FRAC test image needs from its platform
 * (the Cortex-M test harness; not the ECU port interface firmware/include/frac_port.h).
 *
 * Two implementations exist:
 *   src/port_target.c  bare-metal Cortex-M under QEMU (semihosting)
 *   host/port_host.c   the host twin (stdio), same output byte for byte
 */
#ifndef FRAC_CM_PORT_H
#define FRAC_CM_PORT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Called once by the runner before anything else, with main()'s arguments
 * (on target: 0, NULL; the arguments come from semihosting SYS_GET_CMDLINE). */
void frac_cm_port_init(int argc, char **argv);

/* The image's arguments without the program name, separated by single spaces
 * ("" if none). Target: `run-qemu.sh -a "ARGS"` (QEMU -append); host: argv. */
const char *frac_cm_port_cmdline(void);

/* Append bytes to the test output (buffered; flushed at end of line and exit). */
void frac_cm_port_write(const char *s, size_t n);
void frac_cm_port_flush(void);

/* Flush and terminate with this status (0 = all passed). Never returns. */
void frac_cm_port_exit(int status) __attribute__((noreturn));

/* Short platform name, e.g. "cortex-m4/mps2-an386" or "host". */
const char *frac_cm_port_name(void);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_CM_PORT_H */
