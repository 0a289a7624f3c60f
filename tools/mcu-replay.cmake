# vp-mcu-replay: a recorded log through the MCU image over slcan (QEMU), against the host build
if(TARGET vp_fwhost AND TARGET vp_hal_linux)
  add_executable(vp-mcu-replay ${CMAKE_CURRENT_LIST_DIR}/vp-mcu-replay.c)
  target_link_libraries(vp-mcu-replay PRIVATE vp_fwhost vp_hal_linux vp_hal_cli vp_hal m)
  target_compile_options(vp-mcu-replay PRIVATE ${VP_WARNINGS})
  set_target_properties(vp-mcu-replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
