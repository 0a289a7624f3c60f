# tools/vcan-run itself: status/stdout/stderr passthrough, vcan0 inside, a raw
# CAN round trip with can-utils, timeout, missing command, two interfaces.
add_test(NAME hil.vcan_run
         COMMAND ${CMAKE_SOURCE_DIR}/tests/hil/test_vcan_run.sh ${CMAKE_SOURCE_DIR}/tools/vcan-run)
set_tests_properties(hil.vcan_run PROPERTIES ${VP_VCAN_LOCK} LABELS "hil" TIMEOUT 300)
