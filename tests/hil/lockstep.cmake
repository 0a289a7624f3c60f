if(TARGET vp-plant AND TARGET vp-fw AND TARGET vp-loop)
  add_test(NAME hil.lockstep_vcan_vs_membus
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 600 -- ${CMAKE_CURRENT_LIST_DIR}/test_lockstep.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.lockstep_vcan_vs_membus PROPERTIES RESOURCE_LOCK vcan0 LABELS "hil;load" TIMEOUT 700)
endif()
