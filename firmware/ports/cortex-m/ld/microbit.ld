/*
 * QEMU microbit (BBC micro:bit, nRF51822, Cortex-M0), as modelled by QEMU 7.2:
 *   0x00000000 - 0x0003FFFF  code flash, 256 KiB (vector table at 0)
 *   0x10001000 -             UICR
 *   0x20000000 - 0x20003FFF  SRAM, 16 KiB
 *   0x40000000 -             peripherals
 *   0xE000E000 -             System Control Space (SysTick, NVIC, SCB)
 * Used for ARMv6-M (Cortex-M0+ builds): QEMU has no Cortex-M0+ model, the
 * M0 executes the same instruction set.
 */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 16K
}

INCLUDE frac_sections.ld
