# vibrophase machine-bus protocol: codec, E2E, candump log format, bus load.
# Pure C11, no I/O, no heap; also cross-built into the firmware core.
add_library(vp_proto STATIC
  src/e2e.c
  src/codec.c
  src/fresh.c
  src/canlog.c
  src/busload.c
  src/echo.c)
target_include_directories(vp_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vp_proto PUBLIC vp_common)
target_compile_options(vp_proto PRIVATE ${VP_WARNINGS})
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  # the hot codec paths must stay float-only for the Cortex-M4F single-precision FPU
  target_compile_options(vp_proto PRIVATE -Wdouble-promotion -Wconversion)
endif()
