# vp-plant --realtime (CLOCK_MONOTONIC deadlines) with vp-fw over vcan0, SCHED_FIFO (--rt) as on a
# HIL rig. RUN_SERIAL: real time needs the machine's cores, as a HIL rig has them; under ctest -j
# the other sandboxes take them (at -j4 on 2 cores: 2440 late ticks of 6025, no lock). Beside
# stress-ng --cpu 2 --vm 1 (load 7) it passed 1 run of 2 (the other locked only after its 30 s
# wait): SCHED_FIFO outranks the hogs' CPU time, not their memory traffic; not in the load phase.
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl)
  add_test(NAME hil.realtime
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 300 --rt 50 -- ${CMAKE_CURRENT_LIST_DIR}/test_realtime.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.realtime PROPERTIES ${VP_VCAN_LOCK} RUN_SERIAL TRUE LABELS "hil;closedloop" TIMEOUT 400)
endif()
