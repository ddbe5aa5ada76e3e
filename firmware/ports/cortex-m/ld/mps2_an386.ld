/*
 * QEMU mps2-an386 (ARM MPS2 + AN386 FPGA image, Cortex-M4), as modelled by QEMU 7.2:
 *   0x00000000 - 0x003FFFFF  ZBT SSRAM1, 4 MiB   (code; the "flash" of this board,
 *                                                 vector table at 0, VTOR = 0)
 *   0x00400000 - 0x007FFFFF  mirror of SSRAM1
 *   0x01000000 - 0x01003FFF  block RAM, 16 KiB (+3 mirrors)
 *   0x20000000 - 0x203FFFFF  ZBT SSRAM2/3, 4 MiB (data; RAM below)
 *   0x21000000 - 0x21FFFFFF  PSRAM, 16 MiB
 *   0x40000000 -             APB/AHB peripherals (UARTs, timers, FPGA IO)
 *   0xE000E000 -             System Control Space (SysTick, NVIC, SCB)
 * The regions are far larger than any real ECU part: budgets are enforced by
 * scripts/frac_size_report.py, not by the memory map.
 */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

INCLUDE frac_sections.ld
