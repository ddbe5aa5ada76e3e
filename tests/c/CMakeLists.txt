# FRAC C tests.
#
# No-float guard tests (cmake -P scripts: they only compile, run nm and read
# files, so they run in host AND cross builds):
#   nofloat_scan_library            token scan of firmware/{src,include,generated}: 0 lines
#   nofloat_scan_detects_float      the scan finds exactly the 3 bad lines of bad_float.c
#   nofloat_scan_ignores_comments   the scan finds nothing in nofloat_clean_fixture.c
#   nofloat_guard_rejects_double    frac_core's own flags reject bad_float.c
#   symbol_policy_selftest          the undefined-symbol policy rejects/accepts known names
#   frac_core_symbols_clean         frac_core needs no float/libm/heap symbols
# cmocka tests (host builds only):
#   test_fixed                      frac_fixed.h sweeps, boundaries, flags
#   test_law                        the fixed-point FRAC law: FAM, z rule, divide, norm, exp, steps, extremes
#   test_law_mul16                  the same with the Cortex-M0+ 16x16 multiply path (FRAC_MUL16)
#   test_app                        the ECU application: rx checks, faults, scheduling, status
#   test_guard                      run-time integrity checks of the law's context (frac_guard.h)
#   test_e2e                        E2E boundaries: shortest frame, max_delta clamp, delta edges
#   test_crypto                     AES-128 and AES-CMAC against FIPS-197, SP 800-38A, RFC 4493
#   test_secoc                      SecOC-style authenticator and freshness manager, development key
#
# Extension point: tests/c/codec.cmake (another engineer's) is included last;
# there FRAC_HOST_TESTS tells whether cmocka tests are built, and
# frac_add_cmocka_test(<name> SOURCES <files...> [LIBS <libs...>]) adds one.

set(_frac_cmake ${PROJECT_SOURCE_DIR}/firmware/cmake)

set(_frac_scan_list "")
foreach(_d IN LISTS FRAC_NOFLOAT_SCAN_DIRS)
    list(APPEND _frac_scan_list "${FRAC_SOURCE_ROOT}/${_d}")
endforeach()
string(JOIN "|" _frac_scan_paths_abs ${_frac_scan_list})

add_test(NAME nofloat_scan_library
    COMMAND ${CMAKE_COMMAND} "-DFRAC_SCAN_PATHS=${_frac_scan_paths_abs}" -DFRAC_SCAN_EXPECT_LINES=0
            -P ${_frac_cmake}/frac_check_nofloat_tokens.cmake)
add_test(NAME nofloat_scan_detects_float
    COMMAND ${CMAKE_COMMAND} -DFRAC_SCAN_PATHS=${CMAKE_CURRENT_SOURCE_DIR}/bad_float.c
            -DFRAC_SCAN_EXPECT_LINES=3 -P ${_frac_cmake}/frac_check_nofloat_tokens.cmake)
add_test(NAME nofloat_scan_ignores_comments
    COMMAND ${CMAKE_COMMAND} -DFRAC_SCAN_PATHS=${CMAKE_CURRENT_SOURCE_DIR}/nofloat_clean_fixture.c
            -DFRAC_SCAN_EXPECT_LINES=0 -P ${_frac_cmake}/frac_check_nofloat_tokens.cmake)
add_test(NAME symbol_policy_selftest
    COMMAND ${CMAKE_COMMAND} -DFRAC_SELFTEST=ON -P ${_frac_cmake}/frac_check_symbols.cmake)

if(CMAKE_NM)
    list(GET FRAC_CORE_SOURCES 0 _frac_control_source)
    add_test(NAME nofloat_guard_rejects_double
        COMMAND ${CMAKE_COMMAND}
                -DFRAC_CONFIG=${PROJECT_BINARY_DIR}/frac_core_compile.cmake
                -DFRAC_GOOD=${_frac_control_source}
                -DFRAC_BAD=${CMAKE_CURRENT_SOURCE_DIR}/bad_float.c
                -DFRAC_WORK=${CMAKE_CURRENT_BINARY_DIR}/nofloat_guard
                -P ${_frac_cmake}/frac_check_nofloat_compile.cmake)
    add_test(NAME frac_core_symbols_clean
        COMMAND ${CMAKE_COMMAND} -DFRAC_NM=${CMAKE_NM} -DFRAC_FILE=$<TARGET_FILE:frac_core>
                -P ${_frac_cmake}/frac_check_symbols.cmake)
endif()

# --- cmocka tests (host only) ------------------------------------------------
set(FRAC_HOST_TESTS FALSE)
if(NOT CMAKE_CROSSCOMPILING)
    find_package(PkgConfig QUIET)
    if(PKG_CONFIG_FOUND)
        pkg_check_modules(CMOCKA QUIET IMPORTED_TARGET cmocka)
    endif()
    if(TARGET PkgConfig::CMOCKA)
        set(_frac_cmocka PkgConfig::CMOCKA)
    else()
        find_path(FRAC_CMOCKA_INCLUDE_DIR cmocka.h)
        find_library(FRAC_CMOCKA_LIBRARY cmocka)
        if(NOT FRAC_CMOCKA_INCLUDE_DIR OR NOT FRAC_CMOCKA_LIBRARY)
            message(FATAL_ERROR "FRAC: cmocka not found (install libcmocka-dev, or configure with "
                                "-DFRAC_BUILD_TESTS=OFF)")
        endif()
        add_library(frac_cmocka INTERFACE IMPORTED)
        set_target_properties(frac_cmocka PROPERTIES
            INTERFACE_INCLUDE_DIRECTORIES "${FRAC_CMOCKA_INCLUDE_DIR}"
            INTERFACE_LINK_LIBRARIES "${FRAC_CMOCKA_LIBRARY}")
        set(_frac_cmocka frac_cmocka)
    endif()
    set_property(GLOBAL PROPERTY FRAC_CMOCKA_TARGET ${_frac_cmocka})
    # libm for the double references (tests only; the library never links it)
    find_library(FRAC_LIBM m)
    set(FRAC_HOST_TESTS TRUE)

    function(frac_add_cmocka_test name)
        cmake_parse_arguments(PARSE_ARGV 1 _t "" "" "SOURCES;LIBS")
        get_property(_cmocka GLOBAL PROPERTY FRAC_CMOCKA_TARGET)
        add_executable(${name} ${_t_SOURCES})
        target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/c)
        target_link_libraries(${name} PRIVATE frac_core ${_cmocka} ${_t_LIBS})
        if(FRAC_LIBM)
            target_link_libraries(${name} PRIVATE ${FRAC_LIBM})
        endif()
        add_test(NAME ${name} COMMAND ${name})
        set_tests_properties(${name} PROPERTIES TIMEOUT 300)
    endfunction()

    frac_add_cmocka_test(test_fixed SOURCES test_fixed.c)
    frac_add_cmocka_test(test_law SOURCES test_law.c ${PROJECT_SOURCE_DIR}/tests/vectors/frac_paper_params.c)
    target_include_directories(test_law PRIVATE ${PROJECT_SOURCE_DIR}/tests/vectors)
    # test_law again on the host with the Cortex-M0+ multiply path (FRAC_MUL16, firmware/include/frac_fixed.h)
    add_library(frac_law_mul16 STATIC
        ${FRAC_SOURCE_ROOT}/firmware/src/frac_fixed.c ${FRAC_SOURCE_ROOT}/firmware/src/frac_fam.c
        ${FRAC_SOURCE_ROOT}/firmware/src/frac_law.c ${FRAC_SOURCE_ROOT}/firmware/generated/frac_fam_tables.c
        ${FRAC_SOURCE_ROOT}/firmware/generated/frac_calibration.c)
    frac_configure_core_library(frac_law_mul16)
    target_compile_definitions(frac_law_mul16 PRIVATE FRAC_MUL16=1)
    get_property(_frac_cmocka_mul16 GLOBAL PROPERTY FRAC_CMOCKA_TARGET)
    add_executable(test_law_mul16 test_law.c ${PROJECT_SOURCE_DIR}/tests/vectors/frac_paper_params.c)
    target_include_directories(test_law_mul16 PRIVATE ${PROJECT_SOURCE_DIR}/tests/c ${PROJECT_SOURCE_DIR}/tests/vectors)
    target_compile_definitions(test_law_mul16 PRIVATE FRAC_MUL16=1)
    target_link_libraries(test_law_mul16 PRIVATE frac_law_mul16 ${_frac_cmocka_mul16})
    if(FRAC_LIBM)
        target_link_libraries(test_law_mul16 PRIVATE ${FRAC_LIBM})
    endif()
    add_test(NAME test_law_mul16 COMMAND test_law_mul16)

    # test_app: the ECU application (firmware/src/frac_app.c) on the real law.
    frac_add_cmocka_test(test_app SOURCES test_app.c ${FRAC_DEV_KEY_SOURCES})
    frac_add_cmocka_test(test_guard SOURCES test_guard.c)  # run-time integrity checks (frac_guard.h)
    frac_add_cmocka_test(test_e2e SOURCES test_e2e.c)  # E2E boundaries the mutants found unpinned
    target_include_directories(test_app PRIVATE ${PROJECT_SOURCE_DIR}/tests/vectors)

    frac_add_cmocka_test(test_crypto SOURCES test_crypto.c)  # AES-128, AES-CMAC: FIPS-197, SP 800-38A, RFC 4493
    frac_add_cmocka_test(test_secoc SOURCES test_secoc.c ${FRAC_DEV_KEY_SOURCES})  # authenticator, freshness manager
endif()

include(${PROJECT_SOURCE_DIR}/tests/c/codec.cmake OPTIONAL)

# test_xcp, test_xcp_fuzz: the XCP slave (firmware/src/frac_xcp.c, frac_xcp_can.c; docs/xcp.md)
if(FRAC_HOST_TESTS)
    frac_add_cmocka_test(test_xcp SOURCES test_xcp.c)
    frac_add_cmocka_test(test_xcp_fuzz SOURCES test_xcp_fuzz.c)
    # the ECU's XCP binding (frac_ecu_xcp.c) on the real application: write timing, seed & key, fuzzed packets
    frac_add_cmocka_test(test_ecu_xcp SOURCES test_ecu_xcp.c)
    if(UNIX)
        # the stored calibration page: the binding's image checks and frac-ecu's file store (POSIX, no SocketCAN)
        frac_add_cmocka_test(test_ecu_xcp_nvm SOURCES test_ecu_xcp_nvm.c
            ${PROJECT_SOURCE_DIR}/firmware/ports/linux/frac_cal_store.c)
        target_include_directories(test_ecu_xcp_nvm PRIVATE ${PROJECT_SOURCE_DIR}/firmware/ports/linux)
    endif()
    # the libFuzzer target (tests/fuzz/fuzz_xcp.c) compiled with the project's warnings, so it cannot rot
    add_library(fuzz_xcp_compiles OBJECT ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_xcp.c)
    target_include_directories(fuzz_xcp_compiles PRIVATE ${PROJECT_SOURCE_DIR}/tests/c ${FRAC_CORE_INCLUDE_DIRS})
endif()
