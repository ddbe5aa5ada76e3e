/*
 * startup.c - vector table and reset handler for FRAC test images
 * (QEMU mps2-an386 / Cortex-M4 and microbit / Cortex-M0, or real parts with
 * the same layout: vector table at the start of flash).
 *
 * Sequence: copy .data, zero .bss, (optional) enable divide-by-zero trap,
 * run constructors (__libc_init_array -> _init + .init_array), main(),
 * then frac_cm_port_exit(status) -> semihosting SYS_EXIT_EXTENDED.
 */
#include <stdint.h>

#include "frac_cm_port.h"

/* Linker-script symbols (ld/frac_sections.ld). */
extern uint32_t __data_load__[];
extern uint32_t __data_start__[];
extern uint32_t __data_end__[];
extern uint32_t __bss_start__[];
extern uint32_t __bss_end__[];
extern uint32_t __stack_top[];

extern void __libc_init_array(void);
extern int main(int argc, char **argv);
extern void frac_fault_entry(void);
/* Defined only when newlib's rdimon syscalls are linked in (printf & co.). */
extern void initialise_monitor_handles(void) __attribute__((weak));

void Reset_Handler(void);
void SysTick_Handler(void);

typedef void (*frac_vector_fn)(void);
typedef union frac_vector {
    frac_vector_fn handler;
    const void *stack_top;
} frac_vector_t;

/* 32 external IRQ slots (both boards have at most 32 used); none is used by
 * the test images, all go to the fault reporter. */
#define FRAC_CORE_VECTORS 16
#define FRAC_PORT_NUM_IRQS 32
#define FRAC_IRQ_FAULT { .handler = frac_fault_entry }
#define FRAC_IRQ_FAULT_X8 FRAC_IRQ_FAULT, FRAC_IRQ_FAULT, FRAC_IRQ_FAULT, FRAC_IRQ_FAULT, \
                          FRAC_IRQ_FAULT, FRAC_IRQ_FAULT, FRAC_IRQ_FAULT, FRAC_IRQ_FAULT

__attribute__((section(".isr_vector"), used))
const frac_vector_t frac_vector_table[FRAC_CORE_VECTORS + FRAC_PORT_NUM_IRQS] = {
    [0] = { .stack_top = __stack_top },
    [1] = { .handler = Reset_Handler },
    [2] = { .handler = frac_fault_entry },   /* NMI */
    [3] = { .handler = frac_fault_entry },   /* HardFault */
    [4] = { .handler = frac_fault_entry },   /* MemManage  (v7-M) */
    [5] = { .handler = frac_fault_entry },   /* BusFault   (v7-M) */
    [6] = { .handler = frac_fault_entry },   /* UsageFault (v7-M) */
    [11] = { .handler = frac_fault_entry },  /* SVCall */
    [12] = { .handler = frac_fault_entry },  /* DebugMonitor (v7-M) */
    [14] = { .handler = frac_fault_entry },  /* PendSV */
    [15] = { .handler = SysTick_Handler },
    [16] = FRAC_IRQ_FAULT_X8, FRAC_IRQ_FAULT_X8, FRAC_IRQ_FAULT_X8, FRAC_IRQ_FAULT_X8,
};

void Reset_Handler(void)
{
    volatile uint32_t *dst;
    const uint32_t *src = __data_load__;

    for (dst = __data_start__; dst < __data_end__; ++dst, ++src) {
        *dst = *src;
    }
    for (dst = __bss_start__; dst < __bss_end__; ++dst) {
        *dst = 0u;
    }

#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__)
#if !defined(FRAC_PORT_DIV0_TRAP) || FRAC_PORT_DIV0_TRAP
    /* CCR.DIV_0_TRP: integer division by zero faults instead of returning 0,
     * so a library bug cannot hide behind the Cortex-M default. */
    *(volatile uint32_t *)0xE000ED14u |= (1u << 4);
#endif
#endif

    if (initialise_monitor_handles) {
        initialise_monitor_handles();
    }
    __libc_init_array();
    frac_cm_port_exit(main(0, (char **)0));
}
