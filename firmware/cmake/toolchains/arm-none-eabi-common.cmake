# Shared part of the FRAC bare-metal ARM toolchain files.
# Included by arm-none-eabi-cortex-m4.cmake / arm-none-eabi-cortex-m0plus.cmake
# after they set FRAC_CPU_FLAGS, FRAC_CPU and FRAC_QEMU_MACHINE.
#
# Everything here is plain GNU Arm Embedded (Debian gcc-arm-none-eabi + newlib).
# A different prefix (e.g. a vendor toolchain in /opt) can be selected with
#   -DFRAC_ARM_TOOLCHAIN_PREFIX=/opt/gcc-arm/bin/arm-none-eabi-

set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(FRAC_ARM_TOOLCHAIN_PREFIX "arm-none-eabi-" CACHE STRING
    "Prefix of the bare-metal GNU ARM tools (may include a directory)")

set(CMAKE_C_COMPILER   "${FRAC_ARM_TOOLCHAIN_PREFIX}gcc")
set(CMAKE_ASM_COMPILER "${FRAC_ARM_TOOLCHAIN_PREFIX}gcc")
set(CMAKE_CXX_COMPILER "${FRAC_ARM_TOOLCHAIN_PREFIX}g++")
set(CMAKE_AR           "${FRAC_ARM_TOOLCHAIN_PREFIX}ar" CACHE FILEPATH "")
set(CMAKE_RANLIB       "${FRAC_ARM_TOOLCHAIN_PREFIX}ranlib" CACHE FILEPATH "")
set(CMAKE_OBJCOPY      "${FRAC_ARM_TOOLCHAIN_PREFIX}objcopy" CACHE FILEPATH "")
set(CMAKE_OBJDUMP      "${FRAC_ARM_TOOLCHAIN_PREFIX}objdump" CACHE FILEPATH "")
set(CMAKE_SIZE         "${FRAC_ARM_TOOLCHAIN_PREFIX}size" CACHE FILEPATH "")
set(CMAKE_NM           "${FRAC_ARM_TOOLCHAIN_PREFIX}nm" CACHE FILEPATH "")

# Compiler checks cannot link a bare-metal executable without a linker script.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Never pick up host libraries/headers.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# -mfloat-abi=soft on purpose: any float/double use becomes an __aeabi_f*/d*
# call that the no-float check (firmware/ports/cortex-m/scripts/frac_check_symbols.py)
# detects. Section-per-function so --gc-sections and per-module sizes are exact.
set(FRAC_COMMON_FLAGS "${FRAC_CPU_FLAGS} -mthumb -mfloat-abi=soft -ffunction-sections -fdata-sections")

set(CMAKE_C_FLAGS_INIT   "${FRAC_COMMON_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${FRAC_COMMON_FLAGS} -fno-exceptions -fno-rtti")
set(CMAKE_ASM_FLAGS_INIT "${FRAC_COMMON_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${FRAC_COMMON_FLAGS} -Wl,--gc-sections")

# Visible to the projects that use this toolchain.
set(FRAC_CROSS_ARM ON)
# Variables set in a toolchain file are not always visible in try_compile
# sub-projects; forward the ones the flags depend on.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES FRAC_CPU FRAC_CPU_FLAGS FRAC_ARM_TOOLCHAIN_PREFIX)
