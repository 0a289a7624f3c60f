if(TARGET vp-plant AND TARGET vp-fw AND TARGET vp-loop AND TARGET vp-replay)
  add_test(NAME hil.lockstep_vcan_vs_membus
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 600 -- ${CMAKE_CURRENT_LIST_DIR}/test_lockstep.sh ${CMAKE_BINARY_DIR}/bin)
  # 6000 ticks: spin-up, lock at about 2.2 s and 3.8 s locked; in the load phase beside the demo
  set_tests_properties(hil.lockstep_vcan_vs_membus PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;load" TIMEOUT 700
                       ENVIRONMENT "TICKS=6000")
  # a slow peer is waited for: the plant, then the firmware stopped for 2 s in the middle of a
  # lockstep run; the logs stay identical to the in-memory run
  foreach(who plant fw)
    add_test(NAME hil.lockstep_stall_${who}
             COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 300 -- ${CMAKE_CURRENT_LIST_DIR}/test_lockstep.sh ${CMAKE_BINARY_DIR}/bin)
    set_tests_properties(hil.lockstep_stall_${who} PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;load" TIMEOUT 400
                         ENVIRONMENT "TICKS=8000;STALL=${who} 2 1")
  endforeach()
  # three lockstep runs at once, each in its own sandbox, beside stress-ng (host CPU + memory);
  # it brings its own load (not in the "load" label, which test-all --load runs beside hogs)
  add_test(NAME hil.lockstep_load
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/test_lockstep_load.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR})
  set_tests_properties(hil.lockstep_load PROPERTIES RUN_SERIAL TRUE LABELS "hil" TIMEOUT 900)
endif()
