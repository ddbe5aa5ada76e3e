# cmake -P script (ctest nofloat_guard_rejects_double): proves that the
# library's own compile flags reject floating point.
#
#   cmake -DFRAC_CONFIG=<build>/frac_core_compile.cmake -DFRAC_GOOD=<core source>
#         -DFRAC_BAD=tests/c/bad_float.c -DFRAC_WORK=<scratch dir>
#         -P firmware/cmake/frac_check_nofloat_compile.cmake
#
# FRAC_CONFIG (written by the top-level CMakeLists.txt with file(GENERATE))
# holds the compiler and the real flags of target frac_core: CMAKE_C_FLAGS,
# the C99 flag, include dirs, definitions and COMPILE_OPTIONS (warnings,
# sanitizers, FRAC_NOFLOAT_FLAGS, and anything later added to the target).
#
# Steps, all with those flags:
#   A  the control source (a real core source) compiles and passes the symbol policy
#   B  bad_float.c compiles WITHOUT the no-float flags: it is valid, warning-clean C99,
#      so whatever rejects it in C is the guard and nothing else
#   C  bad_float.c is rejected WITH the full flags: by the compiler (gcc
#      -mgeneral-regs-only) or, if it compiles, by the symbol policy (clang lowers
#      double to soft-float calls such as __muldf3; ARM soft-float to __aeabi_dmul)
# The test fails if A or B fails or if C is not rejected.
cmake_minimum_required(VERSION 3.20)
include("${CMAKE_CURRENT_LIST_DIR}/frac_symbol_policy.cmake")

foreach(_v FRAC_CONFIG FRAC_GOOD FRAC_BAD FRAC_WORK)
    if(NOT DEFINED ${_v})
        message(FATAL_ERROR "${CMAKE_CURRENT_LIST_FILE}: -D${_v}=... is required")
    endif()
endforeach()
include("${FRAC_CONFIG}")
file(MAKE_DIRECTORY "${FRAC_WORK}")

separate_arguments(_c_flags NATIVE_COMMAND "${FRAC_C_FLAGS}")
set(_base_flags ${_c_flags} ${FRAC_STD_FLAG})
foreach(_d IN LISTS FRAC_DEFINES)
    list(APPEND _base_flags "-D${_d}")
endforeach()
foreach(_i IN LISTS FRAC_INCLUDES)
    list(APPEND _base_flags "-I${_i}")
endforeach()
set(_opts_full ${FRAC_OPTIONS})
set(_opts_noguard ${FRAC_OPTIONS})
if(FRAC_GUARD_FLAGS)
    list(REMOVE_ITEM _opts_noguard ${FRAC_GUARD_FLAGS})
endif()

function(_frac_compile src obj opts rc_var log_var)
    execute_process(
        COMMAND ${FRAC_CC} ${_base_flags} ${${opts}} -c "${src}" -o "${obj}"
        RESULT_VARIABLE _rc
        OUTPUT_VARIABLE _out
        ERROR_VARIABLE _err
    )
    set(${rc_var} "${_rc}" PARENT_SCOPE)
    set(${log_var} "${_out}${_err}" PARENT_SCOPE)
endfunction()

function(_frac_policy obj out_var)
    if(NOT FRAC_NM)
        message(FATAL_ERROR "no nm tool (CMAKE_NM) to check ${obj}")
    endif()
    frac_undefined_symbols("${FRAC_NM}" "${obj}" _undef)
    frac_symbol_policy_violations(_bad ${_undef})
    set(${out_var} "${_bad}" PARENT_SCOPE)
endfunction()

string(REPLACE ";" " " _guard_txt "${FRAC_GUARD_FLAGS}")
message(STATUS "compiler: ${FRAC_CC}; guard flags: '${_guard_txt}'")

# A: control
set(_obj_good "${FRAC_WORK}/control.o")
file(REMOVE "${_obj_good}")
_frac_compile("${FRAC_GOOD}" "${_obj_good}" _opts_full _rc _log)
if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "A: control ${FRAC_GOOD} does not compile with the library flags:\n${_log}")
endif()
_frac_policy("${_obj_good}" _bad)
if(_bad)
    message(FATAL_ERROR "A: control ${FRAC_GOOD} needs forbidden symbols: ${_bad}")
endif()
message(STATUS "A: control compiles and passes the symbol policy")

# B: the bad source is otherwise valid
set(_obj_b "${FRAC_WORK}/bad_noguard.o")
file(REMOVE "${_obj_b}")
_frac_compile("${FRAC_BAD}" "${_obj_b}" _opts_noguard _rc _log)
if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "B: ${FRAC_BAD} must compile without the guard flags (it must be "
                        "rejected by the guard only), but:\n${_log}")
endif()
message(STATUS "B: bad source compiles when the guard flags are removed")

# C: the guard rejects it
set(_obj_c "${FRAC_WORK}/bad_guard.o")
file(REMOVE "${_obj_c}")
_frac_compile("${FRAC_BAD}" "${_obj_c}" _opts_full _rc _log)
if(NOT _rc EQUAL 0)
    string(REGEX MATCH "[^\n]*error[^\n]*" _first "${_log}")
    message(STATUS "C: guard tripped at compile time: ${_first}")
    return()
endif()
_frac_policy("${_obj_c}" _bad)
if(_bad)
    string(REPLACE ";" " " _bad_txt "${_bad}")
    message(STATUS "C: compiled, guard tripped at the symbol policy: needs ${_bad_txt}")
    return()
endif()
message(FATAL_ERROR "C: ${FRAC_BAD} (uses double) passed every no-float guard: "
                    "neither the compile flags '${_guard_txt}' nor the symbol policy rejected it")
