# cmake -P script: fail if a library/object needs float, libm or heap symbols.
#
#   cmake -DFRAC_NM=<nm> -DFRAC_FILE=<lib.a|obj.o> [-DFRAC_STAMP=<file>] \
#         -P firmware/cmake/frac_check_symbols.cmake
#   cmake -DFRAC_SELFTEST=ON -P firmware/cmake/frac_check_symbols.cmake
#
# With FRAC_STAMP the stamp file is written only on success, so a failing
# check re-runs on the next build. FRAC_SELFTEST checks the policy itself
# against names that must and must not be rejected.
cmake_minimum_required(VERSION 3.20)
include("${CMAKE_CURRENT_LIST_DIR}/frac_symbol_policy.cmake")

if(FRAC_SELFTEST)
    set(_must_reject
        __adddf3 __subsf3 __muldf3 __divdf3 __negdf2 __floatsidf __floatunsidf __floatdisf
        __fixdfsi __fixunsdfdi __extendsfdf2 __truncdfsf2 __ltdf2 __eqsf2 __unorddf2 __powidf2
        __aeabi_dadd __aeabi_fmul __aeabi_ddiv __aeabi_i2d __aeabi_ui2f __aeabi_l2d
        __aeabi_d2iz __aeabi_f2d __aeabi_d2f __aeabi_dcmplt __aeabi_cdcmple __aeabi_cfrcmple
        sqrt sqrtf expf exp log pow floorl fabs ldexp
        malloc calloc realloc free _malloc_r _sbrk)
    set(_must_accept
        __aeabi_uldivmod __aeabi_ldivmod __aeabi_llsl __aeabi_lasr __udivdi3 __divdi3 __umoddi3
        __muldi3 __ashldi3 memcpy memset __asan_report_load8 __ubsan_handle_add_overflow
        frac_exp_neg_q16 exponent floor_state sqrt_table free_list my_malloc __stack_chk_fail)
    frac_symbol_policy_violations(_rejected ${_must_reject})
    list(LENGTH _must_reject _n_want)
    list(LENGTH _rejected _n_got)
    if(NOT _n_got EQUAL _n_want)
        set(_missed ${_must_reject})
        list(REMOVE_ITEM _missed ${_rejected})
        message(FATAL_ERROR "symbol policy self-test: not rejected: ${_missed}")
    endif()
    frac_symbol_policy_violations(_wrong ${_must_accept})
    if(_wrong)
        message(FATAL_ERROR "symbol policy self-test: wrongly rejected: ${_wrong}")
    endif()
    message(STATUS "symbol policy self-test: ${_n_want} forbidden names rejected, "
                   "allowed names accepted")
    return()
endif()

if(NOT FRAC_NM OR NOT FRAC_FILE)
    message(FATAL_ERROR "usage: cmake -DFRAC_NM=<nm> -DFRAC_FILE=<file> -P ${CMAKE_CURRENT_LIST_FILE}")
endif()
frac_undefined_symbols("${FRAC_NM}" "${FRAC_FILE}" _undef)
frac_symbol_policy_violations(_bad ${_undef})
if(_bad)
    string(REPLACE ";" " " _bad_txt "${_bad}")
    message(FATAL_ERROR "FRAC no-float/no-libm/no-heap policy violated: ${FRAC_FILE} needs: ${_bad_txt}")
endif()
list(LENGTH _undef _n)
message(STATUS "FRAC symbol policy OK: ${FRAC_FILE} (${_n} undefined symbols, none forbidden)")
if(FRAC_STAMP)
    file(TOUCH "${FRAC_STAMP}")
endif()
