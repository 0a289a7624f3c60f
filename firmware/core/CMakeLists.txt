# vp_fw: the portable firmware core (pure C11, no heap, no OS). Host and Cortex-M4F.
add_library(vp_fw STATIC
  src/fw.c src/fw_rx.c src/fw_sm.c src/fw_params.c src/fw_od.c src/fw_od_info.c src/fw_est.c
  src/fw_control.c src/fw_share.c src/fw_stiff.c src/fw_afc.c src/fw_model.c src/fw_orbit.c src/fw_shape.c src/fw_tx.c
  src/fw_fresh.c)
target_include_directories(vp_fw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(vp_fw PUBLIC vp_proto m)
target_compile_options(vp_fw PRIVATE ${VP_WARNINGS})
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(vp_fw PRIVATE -Wdouble-promotion -Wconversion)
endif()
if(CMAKE_CROSSCOMPILING AND CMAKE_SIZE)
  add_custom_command(TARGET vp_fw POST_BUILD
    COMMAND ${CMAKE_SIZE} -t $<TARGET_FILE:vp_fw> VERBATIM)
endif()
