# MCU HAL on the host: the bxCAN driver against its register model, the slcan codec and port.
if(NOT TARGET PkgConfig::CMOCKA)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
endif()
set(_mcu ${PROJECT_SOURCE_DIR}/hal/mcu/stm32f4)
add_executable(test_bxcan ${CMAKE_CURRENT_LIST_DIR}/test_bxcan.c ${CMAKE_CURRENT_LIST_DIR}/bxcan_model.c
               ${_mcu}/bxcan.c)
target_compile_definitions(test_bxcan PRIVATE STM32F4_REG_MODEL)
target_include_directories(test_bxcan PRIVATE ${_mcu}/include ${PROJECT_SOURCE_DIR}/firmware/mcu
                                              ${PROJECT_SOURCE_DIR}/hal/include)
target_compile_options(test_bxcan PRIVATE ${VP_WARNINGS})
target_link_libraries(test_bxcan PRIVATE vp_proto PkgConfig::CMOCKA)
add_test(NAME unit.bxcan COMMAND test_bxcan)
set_tests_properties(unit.bxcan PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(test_slcan ${CMAKE_CURRENT_LIST_DIR}/test_slcan.c)
target_compile_options(test_slcan PRIVATE ${VP_WARNINGS})
target_link_libraries(test_slcan PRIVATE vp_hal PkgConfig::CMOCKA)
add_test(NAME unit.slcan COMMAND test_slcan)
set_tests_properties(unit.slcan PROPERTIES LABELS "unit" TIMEOUT 60)
