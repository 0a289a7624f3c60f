# commands a replay cannot fake: canplayer replays of recordings, duplicate nodes (issue 11)
if(TARGET vp-plant AND TARGET vp-fw AND TARGET vpctl)
  add_test(NAME hil.replay
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 800 -- ${CMAKE_CURRENT_LIST_DIR}/test_replay.sh
                   ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/tests/data)
  set_tests_properties(hil.replay PROPERTIES ${VP_VCAN_LOCK} LABELS "hil" TIMEOUT 900)
endif()
# a client written only from the DBC and the EDS (python-can, canmatrix)
if(TARGET vp-plant AND TARGET vp-fw)
  add_test(NAME hil.eds_client
           COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-run -i vcan0 -t 600 -- ${CMAKE_CURRENT_LIST_DIR}/test_eds_client.sh
                   ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR})
  set_tests_properties(hil.eds_client PROPERTIES ${VP_VCAN_LOCK} LABELS "hil;py" TIMEOUT 700)
endif()
