# frac-ecu: the FRAC ECU application as a Linux process on SocketCAN (CAN FD).
#
# Added by the top-level CMakeLists.txt on native Linux builds only. Thin port:
# argument parsing, the raw socket, the clock and the main loop; every check
# and decision is in the portable frac_core (firmware/src/frac_app.c).
#
#   frac-ecu --channel vcan0 [--test-virtual-clock] [--freshness-store FILE] [--no-xcp | --xcp-key-file FILE]
#            [--cal-store FILE] [--rcvbuf BYTES] [--quiet]
#   (docs/ecu.md; the control step runs from its own 1 ms tick unless --test-virtual-clock, a TEST mode)
#
# Tests (no SocketCAN needed):
#   frac_ecu_usage               bad arguments: exit 2 with a one-line message
#   frac_ecu_missing_interface   --channel of a non-existent interface: exit 2, "no such CAN interface"
# On a vcan0 the HIL stage (tests/hil/run-hil-tests.sh: tests/hil/test_hil_vcan.py with the C attack tool
# tests/hil/attack_vcan.c) checks it end to end.

add_executable(frac-ecu frac_ecu_main.c frac_socketcan.c frac_cal_store.c ${FRAC_DEV_KEY_SOURCES})
target_link_libraries(frac-ecu PRIVATE frac_core)
target_include_directories(frac-ecu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(frac-ecu PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)

if(FRAC_BUILD_TESTS)
    add_test(NAME frac_ecu_usage
        COMMAND sh -c "\"$1\" --channel; echo \"exit=$?\"" sh $<TARGET_FILE:frac-ecu>)
    set_tests_properties(frac_ecu_usage PROPERTIES
        PASS_REGULAR_EXPRESSION "unknown or incomplete argument '--channel'.*exit=2")
    add_test(NAME frac_ecu_missing_interface
        COMMAND sh -c "\"$1\" --channel fracnone0 --quiet; echo \"exit=$?\"" sh $<TARGET_FILE:frac-ecu>)
    set_tests_properties(frac_ecu_missing_interface PROPERTIES
        PASS_REGULAR_EXPRESSION "frac-ecu: fracnone0: no such CAN interface\nexit=2")
    # a calibration key that is not 32 hex digits is a usage error, before any socket is opened
    add_test(NAME frac_ecu_bad_xcp_key
        COMMAND sh -c "FRAC_XCP_KEY=00112233 \"$1\" --channel fracnone0; echo \"exit=$?\"" sh $<TARGET_FILE:frac-ecu>)
    set_tests_properties(frac_ecu_bad_xcp_key PROPERTIES
        PASS_REGULAR_EXPRESSION "^frac-ecu: FRAC_XCP_KEY: the XCP key must be 32 hex digits \\(16 bytes\\)\nexit=2")
    add_test(NAME frac_ecu_no_xcp_with_cal_store
        COMMAND sh -c "\"$1\" --channel fracnone0 --no-xcp --cal-store x.bin; echo \"exit=$?\"" sh $<TARGET_FILE:frac-ecu>)
    set_tests_properties(frac_ecu_no_xcp_with_cal_store PROPERTIES
        PASS_REGULAR_EXPRESSION "--no-xcp excludes --xcp-key-file and --cal-store\nexit=2")
endif()
