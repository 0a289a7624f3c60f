if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl)
  foreach(t closedloop faults commands variation)
    add_test(NAME hil.${t}
             COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 800 -- ${CMAKE_CURRENT_LIST_DIR}/test_${t}.sh ${CMAKE_BINARY_DIR}/bin)
    set_tests_properties(hil.${t} PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;closedloop" TIMEOUT 900)
  endforeach()
  # the mismatched plants over vcan in lockstep: in the load phase, beside the hogs (a user's
  # plant is not the model and a user's machine is not quiet)
  set_tests_properties(hil.variation PROPERTIES LABELS "hil;closedloop;load")
endif()
# the best gains of a vp-tune search loaded by vp-fw --config, locked over vcan (issue 15)
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl AND TARGET vp-tune)
  add_test(NAME hil.tuned
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 600 -- ${CMAKE_CURRENT_LIST_DIR}/test_tuned.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.tuned PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;closedloop" TIMEOUT 700)
endif()
# shape targets over vcan (issue 12): the Fig. 2 targets switched while running; a mismatched plant
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl AND TARGET vp-orbit)
  add_test(NAME hil.shape
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 800 -- ${CMAKE_CURRENT_LIST_DIR}/test_shape.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.shape PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;closedloop" TIMEOUT 900)
  add_test(NAME hil.shape_mismatch
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 800 -- env "MISMATCH=k2=42500 m1=60" ${CMAKE_CURRENT_LIST_DIR}/test_shape.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.shape_mismatch PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;closedloop" TIMEOUT 900)
endif()
