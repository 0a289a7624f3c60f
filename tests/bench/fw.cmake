# bench_fw: closed-loop figures of the firmware core (not a ctest); fw_callgrind.sh counts
# the instructions of vp_fw_step per tick.
include(${CMAKE_CURRENT_LIST_DIR}/../fixture/fx.cmake)
if(TARGET vp_fw AND TARGET vp_fx)
  add_executable(bench_fw ${CMAKE_CURRENT_LIST_DIR}/bench_fw.c)
  target_link_libraries(bench_fw PRIVATE vp_fx m)
  target_compile_options(bench_fw PRIVATE ${VP_WARNINGS})
  # bench_variation: the closed loop on non-nominal plants (one factor at a time, --grid)
  add_executable(bench_variation ${CMAKE_CURRENT_LIST_DIR}/bench_variation.c
                 ${CMAKE_CURRENT_LIST_DIR}/bench_variation_grid.c
                 ${CMAKE_CURRENT_LIST_DIR}/bench_variation_events.c)
  target_link_libraries(bench_variation PRIVATE vp_fx vp_params_text vp_common m)
  target_compile_options(bench_variation PRIVATE ${VP_WARNINGS})
  # its --trace agrees with its table (the tool, not a figure)
  add_test(NAME bench.variation_trace COMMAND ${CMAKE_CURRENT_LIST_DIR}/../tools/test_bench_variation_trace.sh
                                              $<TARGET_FILE:bench_variation>)
  set_tests_properties(bench.variation_trace PROPERTIES LABELS "tools" TIMEOUT 120)
  # soak: the closed loop in process for a long simulated time (24 h: 86.4 M ticks)
  add_executable(soak ${CMAKE_CURRENT_LIST_DIR}/soak.c)
  target_link_libraries(soak PRIVATE vp_fx m)
  target_compile_options(soak PRIVATE ${VP_WARNINGS})
endif()
# bench_orbit: the orbit estimate (SHAPE/SHAPEQ) against the plant's true x1, y1
if(TARGET vp_fw AND TARGET vp_fx)
  add_executable(bench_orbit ${CMAKE_CURRENT_LIST_DIR}/bench_orbit.c)
  target_link_libraries(bench_orbit PRIVATE vp_fx m)
  target_compile_options(bench_orbit PRIVATE ${VP_WARNINGS})
endif()
