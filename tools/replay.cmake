# vp-replay: a recorded log replayed through the controller; included by tools/CMakeLists.txt.
# The engine (replay_log.c) is a library of its own: the fuzz harness feeds it too.
if(TARGET vp_fwhost_ini AND TARGET vp_hal_linux)
  add_library(vp_replay STATIC ${CMAKE_CURRENT_LIST_DIR}/replay_log.c)
  target_include_directories(vp_replay PUBLIC ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(vp_replay PUBLIC vp_fwhost vp_hal_linux m)
  target_compile_options(vp_replay PRIVATE ${VP_WARNINGS})
  add_executable(vp-replay ${CMAKE_CURRENT_LIST_DIR}/vp-replay.c)
  target_link_libraries(vp-replay PRIVATE vp_replay vp_fwhost_ini vp_hal_cli m)
  target_compile_options(vp-replay PRIVATE ${VP_WARNINGS})
  set_target_properties(vp-replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
