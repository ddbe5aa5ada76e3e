# FRAC Cortex-M port: bare-metal test images for QEMU, and their host twins.
#
# Stand-alone (from the repository root):
#   cmake -S firmware/ports/cortex-m -B build/cm4 \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/toolchains/arm-none-eabi-cortex-m4.cmake
#   cmake --build build/cm4 -j2 && ctest --test-dir build/cm4
# Host twin (same runner and suites, stdio instead of semihosting):
#   cmake -S firmware/ports/cortex-m -B build/cm-host && cmake --build build/cm-host -j2
# Also usable as add_subdirectory() of the top-level project (it then reuses frac_core).
# Images: frac_selftest (harness), frac_law_vectors, frac_app_cycle (the library on the
# recorded vectors of suites/, see docs/porting.md), frac_secoc (AES/CMAC/SecOC), frac_xcp_vectors (XCP slave),
# frac_ecu_xcp_vectors (the ECU's XCP binding: pages, writes, seed & key, DAQ, NVM image).
#
# Options / variables:
#   FRAC_CORE_SOURCES   library sources built into frac_core (default: firmware/cmake/frac_sources.cmake)
#   FRAC_QEMU_MACHINE   mps2-an386 (Cortex-M4, default of the M4 toolchain) | microbit (Cortex-M0)
#   FRAC_ICOUNT_SHIFT   QEMU -icount shift the images are run with (default 3)
#   FRAC_STACK_SIZE     stack reserved by the linker script (default 0x1000)
cmake_minimum_required(VERSION 3.20)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
    # CMake resolves a relative CMAKE_TOOLCHAIN_FILE against the build and the
    # source directory; accept one relative to the repository root as well
    # (cmake -S firmware/ports/cortex-m -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/toolchains/...).
    if(CMAKE_TOOLCHAIN_FILE AND NOT IS_ABSOLUTE "${CMAKE_TOOLCHAIN_FILE}"
       AND NOT EXISTS "${CMAKE_BINARY_DIR}/${CMAKE_TOOLCHAIN_FILE}"
       AND NOT EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${CMAKE_TOOLCHAIN_FILE}"
       AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/../../../${CMAKE_TOOLCHAIN_FILE}")
        get_filename_component(_frac_tc "${CMAKE_CURRENT_SOURCE_DIR}/../../../${CMAKE_TOOLCHAIN_FILE}" ABSOLUTE)
        set(CMAKE_TOOLCHAIN_FILE "${_frac_tc}" CACHE FILEPATH "Toolchain file" FORCE)
    endif()
    if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
        set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type (MinSizeRel = -Os: size builds)" FORCE)
    endif()
    project(frac_cortex_m LANGUAGES C ASM)
    enable_testing()
    set(FRAC_CM_TOPLEVEL ON)
else()
    enable_language(ASM)
    set(FRAC_CM_TOPLEVEL OFF)
endif()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

get_filename_component(FRAC_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../.." ABSOLUTE)
set(FRAC_CM_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

find_package(Python3 COMPONENTS Interpreter)

# --------------------------------------------------------------------------
# Platform: cross (toolchain file sets FRAC_CROSS_ARM) or host twin
# --------------------------------------------------------------------------
if(FRAC_CROSS_ARM OR (CMAKE_SYSTEM_NAME STREQUAL "Generic" AND CMAKE_C_COMPILER MATCHES "arm-none-eabi"))
    set(FRAC_CM_CROSS ON)
else()
    set(FRAC_CM_CROSS OFF)
endif()

set(FRAC_WARNINGS -Wall -Wextra -Wconversion -Wshadow -Werror -pedantic -Wdouble-promotion -Wfloat-equal)

set(FRAC_ICOUNT_SHIFT 3 CACHE STRING "QEMU -icount shift used to run the images")

if(FRAC_CM_CROSS)
    if(NOT FRAC_CPU)
        message(FATAL_ERROR "Use firmware/cmake/toolchains/arm-none-eabi-cortex-m{4,0plus}.cmake (FRAC_CPU unset)")
    endif()
    if(NOT FRAC_QEMU_MACHINE)
        set(FRAC_QEMU_MACHINE mps2-an386)
    endif()
    if(FRAC_QEMU_MACHINE STREQUAL "mps2-an386")
        set(FRAC_BOARD_LD  "${FRAC_CM_DIR}/ld/mps2_an386.ld")
        set(FRAC_SYSTICK_HZ 25000000)
        set(FRAC_QEMU_CPU cortex-m4)
    elseif(FRAC_QEMU_MACHINE STREQUAL "microbit")
        set(FRAC_BOARD_LD  "${FRAC_CM_DIR}/ld/microbit.ld")
        set(FRAC_SYSTICK_HZ 16000000)
        set(FRAC_QEMU_CPU cortex-m0)
    else()
        message(FATAL_ERROR "FRAC_QEMU_MACHINE=${FRAC_QEMU_MACHINE}: supported are mps2-an386, microbit")
    endif()
    set(FRAC_STACK_SIZE 0x1000 CACHE STRING "Stack reserved by the linker script")
    find_program(FRAC_QEMU qemu-system-arm)
    message(STATUS "FRAC Cortex-M: cpu=${FRAC_CPU} board=${FRAC_QEMU_MACHINE} "
                   "systick=${FRAC_SYSTICK_HZ}Hz icount-shift=${FRAC_ICOUNT_SHIFT}")
    # Per-function stack usage (.su) and call graph with stack info (.ci),
    # next to each object file; read by scripts/frac_stack_report.py.
    set(FRAC_ANALYSIS_FLAGS -fstack-usage -fcallgraph-info=su)
else()
    set(FRAC_ANALYSIS_FLAGS)
    message(STATUS "FRAC Cortex-M port: host twin build (${CMAKE_C_COMPILER_ID})")
endif()

# --------------------------------------------------------------------------
# The library under test
#   FRAC_CORE_SOURCES from the command line, else from firmware/cmake/frac_sources.cmake
#   (the project's one list of core sources), else every firmware/src/*.c.
#   Inside the top-level project an existing frac_core target is reused.
# --------------------------------------------------------------------------
if(NOT DEFINED FRAC_CORE_SOURCES)
    include("${FRAC_ROOT}/firmware/cmake/frac_sources.cmake")
endif()

if(TARGET frac_core)
    if(FRAC_CM_CROSS)
        target_compile_options(frac_core PRIVATE ${FRAC_ANALYSIS_FLAGS})
    endif()
    message(STATUS "FRAC core: reusing target frac_core")
else()
    add_library(frac_core STATIC ${FRAC_CORE_SOURCES})
    target_include_directories(frac_core PUBLIC ${FRAC_CORE_INCLUDE_DIRS})
    target_compile_options(frac_core PRIVATE ${FRAC_WARNINGS} ${FRAC_ANALYSIS_FLAGS})
    message(STATUS "FRAC core sources: ${FRAC_CORE_SOURCES}")
endif()

# --------------------------------------------------------------------------
# Runner + platform layer
# --------------------------------------------------------------------------
add_library(frac_cm_runner OBJECT runner/frac_runner.c)
target_include_directories(frac_cm_runner PUBLIC include)
target_compile_options(frac_cm_runner PRIVATE ${FRAC_WARNINGS} ${FRAC_ANALYSIS_FLAGS})

if(FRAC_CM_CROSS)
    add_library(frac_cm_port OBJECT
        src/startup.c src/init_fini.c src/semihost.c src/port_target.c
        src/systick_cost.c src/port_asm.S)
    target_compile_definitions(frac_cm_port PRIVATE
        FRAC_SYSTICK_HZ=${FRAC_SYSTICK_HZ}u
        FRAC_ICOUNT_SHIFT=${FRAC_ICOUNT_SHIFT}
        FRAC_PORT_CPU_NAME="${FRAC_CPU}"
        FRAC_PORT_BOARD_NAME="${FRAC_QEMU_MACHINE}")
else()
    add_library(frac_cm_port OBJECT host/port_host.c)
endif()
target_include_directories(frac_cm_port PUBLIC include)
target_compile_options(frac_cm_port PRIVATE
    $<$<COMPILE_LANGUAGE:C>:${FRAC_WARNINGS} ${FRAC_ANALYSIS_FLAGS}>)

# --------------------------------------------------------------------------
# frac_add_test_image(<name> SOURCES <suite .c files> [LIBS <libs>])
#   Builds <name>.elf (target) or <name> (host) from the runner, the platform
#   layer, the suite sources and the libraries; on target also <name>.map,
#   <name>.lst (disassembly) and a size print, and registers a ctest
#   "<name>.qemu" that runs it under QEMU (exit status = test result).
# --------------------------------------------------------------------------
set(FRAC_TEST_IMAGES "" CACHE INTERNAL "")
function(frac_add_test_image name)
    cmake_parse_arguments(IMG "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${IMG_SOURCES} $<TARGET_OBJECTS:frac_cm_runner> $<TARGET_OBJECTS:frac_cm_port>)
    target_include_directories(${name} PRIVATE "${FRAC_CM_DIR}/include")
    target_compile_options(${name} PRIVATE ${FRAC_WARNINGS} ${FRAC_ANALYSIS_FLAGS})
    target_link_libraries(${name} PRIVATE ${IMG_LIBS})
    if(FRAC_CM_CROSS)
        set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS
            "${FRAC_BOARD_LD};${FRAC_CM_DIR}/ld/frac_sections.ld")
        target_link_options(${name} PRIVATE
            -T "${FRAC_BOARD_LD}" -L "${FRAC_CM_DIR}/ld"
            -nostartfiles --specs=nano.specs --specs=rdimon.specs
            -Wl,--defsym=__stack_size=${FRAC_STACK_SIZE}
            -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map
            -Wl,--print-memory-usage -Wl,--fatal-warnings)
        add_custom_command(TARGET ${name} POST_BUILD
            COMMAND ${CMAKE_OBJDUMP} -d -C $<TARGET_FILE:${name}> > $<TARGET_FILE_DIR:${name}>/${name}.lst
            COMMAND ${CMAKE_SIZE} -B $<TARGET_FILE:${name}>
            VERBATIM)
        if(FRAC_QEMU)
            add_test(NAME ${name}.qemu
                COMMAND "${FRAC_ROOT}/tests/target/run-qemu.sh" -m ${FRAC_QEMU_MACHINE}
                        -s ${FRAC_ICOUNT_SHIFT} $<TARGET_FILE:${name}>)
        endif()
    else()
        add_test(NAME ${name}.host COMMAND ${name})
    endif()
    set(FRAC_TEST_IMAGES "${FRAC_TEST_IMAGES};${name}" CACHE INTERNAL "")
endfunction()

frac_add_test_image(frac_selftest SOURCES selftest/suite_selftest.c)

# The library: recorded law vectors (suites/frac_target_vectors.c, generated by
# python -m frac.codegen.target_vectors) through frac_controller_step, and the ECU
# application's receive + step + transmit cycle on the same frames.
add_library(frac_cm_vectors STATIC suites/frac_target_vectors.c suites/suite_frames.c)  # + the suites' frames
target_include_directories(frac_cm_vectors PUBLIC suites)
target_link_libraries(frac_cm_vectors PUBLIC frac_core)
target_compile_options(frac_cm_vectors PRIVATE ${FRAC_WARNINGS})
frac_add_test_image(frac_law_vectors SOURCES suites/law_vectors.c LIBS frac_cm_vectors frac_core)
frac_add_test_image(frac_app_cycle SOURCES suites/app_cycle.c ${FRAC_ROOT}/firmware/keys/frac_secoc_dev_key.c
    LIBS frac_cm_vectors frac_core)
frac_add_test_image(frac_secoc SOURCES suites/secoc.c ${FRAC_ROOT}/firmware/keys/frac_secoc_dev_key.c LIBS frac_core)
frac_add_test_image(frac_xcp_vectors SOURCES suites/xcp_vectors.c LIBS frac_core)  # XCP slave, docs/xcp.md
# The ECU's XCP binding (frac_ecu_xcp.c) on the real app and law, docs/xcp.md 11.
frac_add_test_image(frac_ecu_xcp_vectors SOURCES suites/ecu_xcp_vectors.c LIBS frac_cm_vectors frac_core)

# Harness self-tests: exit statuses and fault reporting on target.
if(FRAC_CM_CROSS AND FRAC_QEMU)
    foreach(_case_status fail:1 fault:2 exit42:42 wrap:0)
        string(REPLACE ":" ";" _cs "${_case_status}")
        list(GET _cs 0 _case)
        list(GET _cs 1 _status)
        add_test(NAME frac_selftest.${_case}
            COMMAND "${FRAC_ROOT}/tests/target/run-qemu.sh" -m ${FRAC_QEMU_MACHINE}
                    -s ${FRAC_ICOUNT_SHIFT} -a ${_case} -x ${_status} $<TARGET_FILE:frac_selftest>)
    endforeach()
endif()

# --------------------------------------------------------------------------
# Checks: no floating point / libm, sizes vs budgets, stack depth
# --------------------------------------------------------------------------
if(FRAC_CM_CROSS AND Python3_FOUND)
    set(_scripts "${FRAC_CM_DIR}/scripts")
    set(_budgets "${FRAC_CM_DIR}/budgets.json")
    set(_images frac_law_vectors frac_app_cycle frac_secoc frac_xcp_vectors frac_ecu_xcp_vectors)
    set(_libs $<TARGET_FILE:frac_core>)
    set(_maps)
    set(_elfs)
    set(_map_args)
    set(_elf_args)
    foreach(_img IN LISTS _images)
        list(APPEND _maps $<TARGET_FILE_DIR:${_img}>/${_img}.map)
        list(APPEND _elfs $<TARGET_FILE:${_img}>)
        list(APPEND _map_args --map $<TARGET_FILE_DIR:${_img}>/${_img}.map)
        list(APPEND _elf_args --elf $<TARGET_FILE:${_img}>)
    endforeach()

    # No float helper, no libm, no FPU instruction in the images or the libraries.
    add_test(NAME frac_cm_check_symbols
        COMMAND Python3::Interpreter "${_scripts}/frac_check_symbols.py"
                --nm ${CMAKE_NM} --objdump ${CMAKE_OBJDUMP} --disasm ${_map_args}
                ${_elfs} ${_libs})

    # Sizes: post-link per module of each image (a group is checked in the images its
    # "images" patterns name), pre-link per object of the libraries (upper bound), and
    # the state objects of the suites (symbol budgets), all against budgets.json.
    set(_size_cmd Python3::Interpreter "${_scripts}/frac_size_report.py"
        --size ${CMAKE_SIZE} --nm ${CMAKE_NM} --budgets "${_budgets}"
        ${_map_args} ${_elf_args} --objects ${_libs})
    add_custom_target(frac_cm_size_report COMMAND ${_size_cmd} DEPENDS ${_images} VERBATIM USES_TERMINAL)
    add_test(NAME frac_cm_size_budgets COMMAND ${_size_cmd})

    # Worst stack depth from the .su/.ci files of the whole build tree (per-root budgets;
    # frac_core's objects live in the top-level binary directory when this directory is a
    # subdirectory of the top-level project).
    set(_stack_cmd Python3::Interpreter "${_scripts}/frac_stack_report.py"
        --budgets "${_budgets}" --cpu ${FRAC_CPU} "${CMAKE_BINARY_DIR}")
    add_custom_target(frac_cm_stack_report COMMAND ${_stack_cmd} DEPENDS ${_images} VERBATIM USES_TERMINAL)
    add_test(NAME frac_cm_stack_budgets COMMAND ${_stack_cmd})
endif()
