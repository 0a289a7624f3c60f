# vp_model: pure plant-model library (no I/O, no heap, no text; libm only). Also cross-built
# for Cortex-M4F in the arm preset, where cmake/check-libm-only.sh checks that every symbol it
# needs from outside comes from libm (or is one of the memcpy/memset family GCC requires).
add_library(vp_model STATIC src/params_table.c src/params.c src/params_eigen.c src/plant.c
                            src/plant_integ.c src/plant_sensors.c src/freq.c src/synth.c)
target_include_directories(vp_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(vp_model PRIVATE ${VP_WARNINGS})
target_link_libraries(vp_model PUBLIC vp_common m)
if(CMAKE_CROSSCOMPILING)
  separate_arguments(_vp_mcu_flags UNIX_COMMAND "${VP_MCU_FLAGS}")
  # the MCU build: every symbol the model needs from outside itself is libm's (or memcpy/memset,
  # which GCC requires of any C environment, or the compiler's runtime)
  add_custom_command(TARGET vp_model POST_BUILD
    COMMAND ${CMAKE_SOURCE_DIR}/cmake/check-libm-only.sh $<TARGET_FILE:vp_model> ${CMAKE_C_COMPILER}
            ${_vp_mcu_flags}
    COMMAND ${CMAKE_SIZE} -t $<TARGET_FILE:vp_model> VERBATIM)
endif()
