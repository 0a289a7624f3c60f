# lockstep with a dead peer (plant killed, controller killed): reported, drives stopped in time
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl)
  add_test(NAME hil.peer_dead
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 300 -- ${CMAKE_CURRENT_LIST_DIR}/test_peer_dead.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(hil.peer_dead PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;closedloop" TIMEOUT 400)
endif()
