# HAL benchmarks (executables only, no add_test): run inside tools/vcan-run,
#   tools/vcan-run -i vcan0 -- bench_pingpong [N [IFACE]]
vp_uml_executable(bench_pingpong ${CMAKE_CURRENT_LIST_DIR}/bench_pingpong.c)
