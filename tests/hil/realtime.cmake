# vp-plant --realtime (CLOCK_MONOTONIC deadlines) with vp-fw over vcan0, SCHED_FIFO (--rt) as on a
# HIL rig
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl)
  add_test(NAME hil.realtime
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 300 --rt 50 -- ${CMAKE_CURRENT_LIST_DIR}/test_realtime.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.realtime PROPERTIES RESOURCE_LOCK vcan0 LABELS "hil;closedloop" TIMEOUT 400)
endif()
