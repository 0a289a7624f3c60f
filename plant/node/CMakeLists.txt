# The plant's CAN node role (pure: model + codec), its host runner (one tick loop behind hal_can_t
# with the pacing policies; clock injected) and the vp-plant program that binds them to SocketCAN
# and a clock.
add_library(vp_pnode STATIC pnode.c gstats.c)
target_include_directories(vp_pnode PUBLIC include)
target_link_libraries(vp_pnode PUBLIC vp_model vp_params_text vp_proto)
target_compile_options(vp_pnode PRIVATE ${VP_WARNINGS})

add_library(vp_prun STATIC prun.c)
target_include_directories(vp_prun PUBLIC include)
target_link_libraries(vp_prun PUBLIC vp_pnode vp_hal)
target_compile_options(vp_prun PRIVATE ${VP_WARNINGS})

if(TARGET vp_hal_linux)
  add_executable(vp-plant vp_plant_main.c vp_plant_out.c)
  target_link_libraries(vp-plant PRIVATE vp_prun vp_params_load vp_hal_linux vp_hal_cli m)
  target_compile_options(vp-plant PRIVATE ${VP_WARNINGS})
  set_target_properties(vp-plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
