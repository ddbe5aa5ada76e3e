# FRAC compiler flags: warnings, sanitizers, and the no-float guard.
#
# Included once from the top-level CMakeLists.txt, BEFORE any target is
# created (the warning and sanitizer flags are directory-wide so that every
# target, including tests added later, gets them).
#
# Variables set:
#   FRAC_WARNING_FLAGS   warnings, -Werror included (gcc and clang)
#   FRAC_SANITIZE_FLAGS  ASan + UBSan flags when FRAC_SANITIZE=ON, else empty
#   FRAC_NOFLOAT_FLAGS   compile flags that make floating point a compile
#                        error for library sources (x86 host only), or empty
#
# Functions:
#   frac_configure_core_library(<target>)  include dirs + no-float flags for a
#                                          target built from FRAC_CORE_SOURCES

include(CheckCCompilerFlag)

set(FRAC_WARNING_FLAGS
    -Wall
    -Wextra
    -Wconversion
    -Wshadow
    -Werror
    -pedantic
    -Wdouble-promotion
    -Wfloat-equal
)

if(NOT CMAKE_C_COMPILER_ID MATCHES "^(GNU|Clang|AppleClang)$")
    message(WARNING "FRAC: compiler '${CMAKE_C_COMPILER_ID}' is not gcc or clang; "
                    "the warning set assumes gcc/clang syntax.")
endif()
add_compile_options(${FRAC_WARNING_FLAGS})

# --- sanitizers -----------------------------------------------------------
set(FRAC_SANITIZE_FLAGS "")
if(FRAC_SANITIZE)
    if(CMAKE_CROSSCOMPILING)
        message(FATAL_ERROR "FRAC_SANITIZE=ON is a host-only option (cross-compiling for "
                            "${CMAKE_SYSTEM_NAME}/${CMAKE_SYSTEM_PROCESSOR}).")
    endif()
    set(FRAC_SANITIZE_FLAGS
        -fsanitize=address,undefined
        -fno-sanitize-recover=all
        -fno-omit-frame-pointer
    )
    # compile AND link flags of every target in the project
    add_compile_options(${FRAC_SANITIZE_FLAGS})
    add_link_options(${FRAC_SANITIZE_FLAGS})
endif()

# --- no-float guard (1): the compiler refuses floating point ---------------
# gcc on x86 rejects any float/double code under -mgeneral-regs-only
# ("SSE register return with SSE disabled"). clang accepts the flag but lowers
# float to soft-float library calls instead; those are caught by the
# undefined-symbol policy (firmware/cmake/frac_symbol_policy.cmake), which runs on the
# built library as part of the build (target frac_core_symbol_check).
# Applied only on an x86 host build: the cross build must not get host flags.
set(FRAC_NOFLOAT_FLAGS "")
if(NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|i[3-6]86|x86)$")
    check_c_compiler_flag(-mgeneral-regs-only FRAC_HAVE_MGENERAL_REGS_ONLY)
    if(FRAC_HAVE_MGENERAL_REGS_ONLY)
        set(FRAC_NOFLOAT_FLAGS -mgeneral-regs-only)
    endif()
endif()

function(frac_configure_core_library target)
    target_include_directories(${target} PUBLIC ${FRAC_CORE_INCLUDE_DIRS})
    target_compile_options(${target} PRIVATE ${FRAC_NOFLOAT_FLAGS})
    set_target_properties(${target} PROPERTIES
        C_STANDARD 99
        C_STANDARD_REQUIRED ON
        C_EXTENSIONS OFF
    )
endfunction()
