# FRAC toolchain file: Cortex-M0+ (ARMv6-M), soft-float ABI, Thumb-1 (+ a few Thumb-2).
# No hardware divide, no 32x32->64 multiply: those become __aeabi_idiv/__aeabi_lmul
# helper calls from libgcc (integer, allowed). Float helpers are not allowed.
#   cmake -S <src> -B build/cm0 -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/toolchains/arm-none-eabi-cortex-m0plus.cmake
# QEMU has no Cortex-M0+ model; ARMv6-M code runs on its Cortex-M0 (board microbit, nRF51822).
set(FRAC_CPU "cortex-m0plus")
set(FRAC_CPU_FLAGS "-mcpu=cortex-m0plus")
set(FRAC_QEMU_MACHINE "microbit" CACHE STRING "QEMU machine for on-target tests")
include("${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake")
