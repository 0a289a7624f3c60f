# The MCU image under QEMU (netduinoplus2 = STM32F405), from the host build that runs the HIL
# tests: the image comes from the arm preset (tools/test-all builds it first).
if(NOT VP_HIL OR NOT TARGET vp-mcu-replay)
  return()
endif()
set(VP_MCU_IMAGE ${PROJECT_SOURCE_DIR}/build/arm/bin/vp-mcu.elf CACHE FILEPATH
    "the STM32F405 image of the QEMU tests (cmake --preset arm && cmake --build --preset arm)")
add_test(NAME mcu.qemu_replay COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_qemu_replay.sh
         ${CMAKE_BINARY_DIR}/bin ${VP_MCU_IMAGE} ${PROJECT_SOURCE_DIR}/tests/data)
set_tests_properties(mcu.qemu_replay PROPERTIES LABELS "hil;qemu" TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME mcu.qemu_closedloop COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_qemu_closedloop.sh
         ${CMAKE_BINARY_DIR}/bin ${VP_MCU_IMAGE})
set_tests_properties(mcu.qemu_closedloop PROPERTIES LABELS "hil;qemu" TIMEOUT 600
                     SKIP_RETURN_CODE 77)
