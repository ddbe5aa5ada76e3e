/*
 * port_asm.S - code whose instruction count must be exact, and the fault entry.
 * Valid for ARMv6-M (Cortex-M0/M0+) and ARMv7-M/ARMv7E-M (Cortex-M3/M4).
 */
    .syntax unified
    .thumb
    .text

/* void frac_cost_empty(void *ctx): exactly 1 instruction. */
    .section .text.frac_cost_empty, "ax", %progbits
    .global frac_cost_empty
    .type   frac_cost_empty, %function
    .thumb_func
frac_cost_empty:
    bx      lr
    .size   frac_cost_empty, . - frac_cost_empty

/* void frac_cost_loop(void *n): r0 = n >= 1 iterations of 2 instructions,
 * plus the return: exactly 2n + 1 instructions. */
    .section .text.frac_cost_loop, "ax", %progbits
    .global frac_cost_loop
    .type   frac_cost_loop, %function
    .thumb_func
frac_cost_loop:
1:  subs    r0, r0, #1
    bne     1b
    bx      lr
    .size   frac_cost_loop, . - frac_cost_loop

/* HardFault (and every unexpected exception): pass the stacked frame and
 * EXC_RETURN to frac_fault_report(const uint32_t *frame, uint32_t exc_return). */
    .section .text.frac_fault_entry, "ax", %progbits
    .global frac_fault_entry
    .type   frac_fault_entry, %function
    .thumb_func
frac_fault_entry:
    movs    r0, #4
    mov     r1, lr
    tst     r0, r1
    beq     1f
    mrs     r0, psp
    b       2f
1:  mrs     r0, msp
2:  ldr     r2, =frac_fault_report
    bx      r2
    .size   frac_fault_entry, . - frac_fault_entry
    .ltorg
