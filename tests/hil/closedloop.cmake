if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl)
  foreach(t closedloop faults commands)
    add_test(NAME hil.${t}
             COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 800 -- ${CMAKE_CURRENT_LIST_DIR}/test_${t}.sh ${CMAKE_BINARY_DIR}/bin)
    set_tests_properties(hil.${t} PROPERTIES RESOURCE_LOCK vcan0 LABELS "hil;closedloop" TIMEOUT 900)
  endforeach()
endif()
