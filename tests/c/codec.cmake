# CAN codec tests (cmocka): the cantools-generated codec firmware/generated/frac_can.c
# and the E2E helpers firmware/src/frac_e2e.c against the shared vectors
# tests/vectors/codec_vectors.h (python -m frac.codegen.codec_vectors).
#
# Included by the top-level CMakeLists.txt after enable_testing():
#   include(${PROJECT_SOURCE_DIR}/tests/c/codec.cmake OPTIONAL)
# Builds from the sources directly; depends on no other target.
# Skipped when cross-compiling (the test runs on the host); otherwise cmocka is required.

if(TARGET frac_codec_test)
    return()  # included twice
endif()
if(CMAKE_CROSSCOMPILING)
    message(STATUS "frac codec tests: cross-compiling, not built")
    return()
endif()

set(FRAC_CODEC_TEST_ROOT "${PROJECT_SOURCE_DIR}")

find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
    pkg_check_modules(FRAC_CMOCKA QUIET IMPORTED_TARGET cmocka)
endif()
if(TARGET PkgConfig::FRAC_CMOCKA)
    set(FRAC_CMOCKA_LINK PkgConfig::FRAC_CMOCKA)
else()
    find_library(FRAC_CMOCKA_LIBRARY NAMES cmocka)
    find_path(FRAC_CMOCKA_INCLUDE_DIR NAMES cmocka.h)
    if(NOT FRAC_CMOCKA_LIBRARY OR NOT FRAC_CMOCKA_INCLUDE_DIR)
        message(FATAL_ERROR "frac codec tests need cmocka (Debian: apt-get install libcmocka-dev)")
    endif()
    set(FRAC_CMOCKA_LINK "${FRAC_CMOCKA_LIBRARY}")
endif()

add_executable(frac_codec_test
    "${FRAC_CODEC_TEST_ROOT}/tests/c/test_codec.c"
    "${FRAC_CODEC_TEST_ROOT}/firmware/generated/frac_can.c"
    "${FRAC_CODEC_TEST_ROOT}/firmware/src/frac_e2e.c")
target_include_directories(frac_codec_test PRIVATE
    "${FRAC_CODEC_TEST_ROOT}/firmware/include"
    "${FRAC_CODEC_TEST_ROOT}/firmware/generated"
    "${FRAC_CODEC_TEST_ROOT}/tests/vectors")
if(FRAC_CMOCKA_INCLUDE_DIR)
    target_include_directories(frac_codec_test PRIVATE "${FRAC_CMOCKA_INCLUDE_DIR}")
endif()
target_link_libraries(frac_codec_test PRIVATE ${FRAC_CMOCKA_LINK})
set_target_properties(frac_codec_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(frac_codec_test PRIVATE -Wall -Wextra -Wconversion -Wshadow -Werror)
endif()

add_test(NAME frac_codec COMMAND frac_codec_test)
