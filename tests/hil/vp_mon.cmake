# vp-mon live over vcan0: a locked lockstep run, then a plant stall (tests/hil/test_vp_mon.sh)
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl AND TARGET vp-mon)
  add_test(NAME hil.vp_mon
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 300 -- ${CMAKE_CURRENT_LIST_DIR}/test_vp_mon.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.vp_mon PROPERTIES ${VP_VCAN_LOCK} LABELS "hil" TIMEOUT 400)
endif()
