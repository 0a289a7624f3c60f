# vp-replay: a recorded log replayed through the controller; included by tools/CMakeLists.txt
if(TARGET vp_fwhost_ini AND TARGET vp_hal_linux)
  add_executable(vp-replay ${CMAKE_CURRENT_LIST_DIR}/vp-replay.c)
  target_link_libraries(vp-replay PRIVATE vp_fwhost vp_fwhost_ini vp_hal_linux vp_hal_cli m)
  target_compile_options(vp-replay PRIVATE ${VP_WARNINGS})
  set_target_properties(vp-replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
