# hal/mcu: the microcontroller side of the HAL seams (cross builds only).
#   vp_hal_stm32f4  STM32F405 startup, clock tree, tick, watchdog, USART, bxCAN driver
#   vp_hal_slcan    slcan (LAWICEL) codec and CAN port over a byte stream (pure, as on the host)
# The bxCAN driver is also built on the host against a register model: tests/unit/mcu.cmake.
add_library(vp_hal_slcan STATIC ${PROJECT_SOURCE_DIR}/hal/common/slcan.c)
target_include_directories(vp_hal_slcan PUBLIC ${PROJECT_SOURCE_DIR}/hal/include)
target_link_libraries(vp_hal_slcan PUBLIC vp_proto)
target_compile_options(vp_hal_slcan PRIVATE ${VP_WARNINGS})

add_library(vp_hal_stm32f4 STATIC stm32f4/startup.c stm32f4/system.c stm32f4/usart.c
                                  stm32f4/bxcan.c)
target_include_directories(vp_hal_stm32f4 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/stm32f4/include
                                                 ${PROJECT_SOURCE_DIR}/hal/include)
target_link_libraries(vp_hal_stm32f4 PUBLIC vp_proto)
target_compile_options(vp_hal_stm32f4 PRIVATE ${VP_WARNINGS})
set(VP_STM32F405_LD ${CMAKE_CURRENT_SOURCE_DIR}/stm32f4/stm32f405.ld CACHE INTERNAL "")
