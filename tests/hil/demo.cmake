# the demo end to end (tools/demo --bin, its own vcan sandbox). Label "demo": test-all runs it
# beside stress-ng in the load phase, not in the plain HIL phase.
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl AND TARGET vp-mon)
  add_test(NAME hil.demo COMMAND ${CMAKE_CURRENT_LIST_DIR}/test_demo.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR})
  set_tests_properties(hil.demo PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;demo" TIMEOUT 1200)
endif()
