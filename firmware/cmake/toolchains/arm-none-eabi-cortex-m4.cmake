# FRAC toolchain file: Cortex-M4 (ARMv7E-M), soft-float ABI, Thumb-2.
#   cmake -S <src> -B build/cm4 -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/toolchains/arm-none-eabi-cortex-m4.cmake
# QEMU board used by the test harness: mps2-an386 (Cortex-M4, 25 MHz SysTick clock).
set(FRAC_CPU "cortex-m4")
set(FRAC_CPU_FLAGS "-mcpu=cortex-m4")
set(FRAC_QEMU_MACHINE "mps2-an386" CACHE STRING "QEMU machine for on-target tests")
include("${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake")
