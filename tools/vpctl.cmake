if(TARGET vp_fwhost AND TARGET vp_hal_linux)
  add_executable(vpctl ${CMAKE_CURRENT_LIST_DIR}/vpctl.c ${CMAKE_CURRENT_LIST_DIR}/vpctl_watch.c
    ${CMAKE_CURRENT_LIST_DIR}/vpctl_bus.c)
  target_link_libraries(vpctl PRIVATE vp_fwhost vp_hal_linux vp_hal_cli m)
  target_compile_options(vpctl PRIVATE ${VP_WARNINGS})
  set_target_properties(vpctl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
