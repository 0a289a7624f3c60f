# vp-mcu: the controller image for the STM32F405 (Cortex-M4F): the core, fwhost (the same
# stepping rules as vp-fw) and hal/mcu. Outputs in bin/: vp-mcu.elf, .bin, .hex, .map and the
# size report (firmware/mcu/size-report.sh: flash, RAM, stack reserve, no heap).
add_library(vp_fwhost_mcu STATIC ${PROJECT_SOURCE_DIR}/firmware/host/fwhost.c)
target_include_directories(vp_fwhost_mcu PUBLIC ${PROJECT_SOURCE_DIR}/firmware/host)
target_link_libraries(vp_fwhost_mcu PUBLIC vp_fw vp_proto)
target_compile_options(vp_fwhost_mcu PRIVATE ${VP_WARNINGS})

set(_bin ${CMAKE_BINARY_DIR}/bin)
add_executable(vp-mcu vp_mcu.c budget.c)
set_target_properties(vp-mcu PROPERTIES SUFFIX .elf RUNTIME_OUTPUT_DIRECTORY ${_bin}
                                        LINK_DEPENDS ${VP_STM32F405_LD})
target_include_directories(vp-mcu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(vp-mcu PRIVATE ${VP_WARNINGS})
target_link_libraries(vp-mcu PRIVATE vp_fwhost_mcu vp_fw vp_hal_stm32f4 vp_hal_slcan vp_proto m)
target_link_options(vp-mcu PRIVATE -nostartfiles -T${VP_STM32F405_LD} -Wl,--wrap=vp_fw_step
                    -Wl,-Map=${_bin}/vp-mcu.map -Wl,--no-warn-rwx-segments)
# VP_MCU_PROFILE: the core's calls into libm, E2E, estimator and AFC compensation timed too
option(VP_MCU_PROFILE "profile build of the MCU image (firmware/mcu/profile.c)" OFF)
if(VP_MCU_PROFILE)
  target_sources(vp-mcu PRIVATE profile.c)
  target_compile_definitions(vp-mcu PRIVATE VP_MCU_PROFILE)
  foreach(f cosf sinf atan2f expf vp_e2e_open vp_e2e_seal vp_fw_est_update vp_fw_afc_update_comp
            vp_fw_params_check)
    target_link_options(vp-mcu PRIVATE -Wl,--wrap=${f})
  endforeach()
endif()
add_custom_command(TARGET vp-mcu POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:vp-mcu> ${_bin}/vp-mcu.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:vp-mcu> ${_bin}/vp-mcu.hex
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/size-report.sh $<TARGET_FILE:vp-mcu>
  BYPRODUCTS ${_bin}/vp-mcu.bin ${_bin}/vp-mcu.hex ${_bin}/vp-mcu.map
  VERBATIM)
