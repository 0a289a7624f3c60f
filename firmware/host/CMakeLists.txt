# The firmware on a Linux host: when to step the core (fwhost, no I/O) and the
# vp-fw program binding it to SocketCAN.
add_library(vp_fwhost STATIC fwhost.c fwhost_timer.c fwhost_params.c)
target_include_directories(vp_fwhost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vp_fwhost PUBLIC vp_fw vp_proto)
target_compile_options(vp_fwhost PRIVATE ${VP_WARNINGS})

# parameters from/to INI files (inih, reads files: host only)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
add_library(vp_fwhost_ini STATIC fwhost_ini.c fwhost_os.c fwhost_eds.c)
target_include_directories(vp_fwhost_ini PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vp_fwhost_ini PUBLIC vp_fwhost PkgConfig::INIH)
target_compile_options(vp_fwhost_ini PRIVATE ${VP_WARNINGS})

if(NOT TARGET vp_hal_linux)
  return()
endif()
add_executable(vp-fw vp_fw_main.c vp_fw_loop.c)
target_link_libraries(vp-fw PRIVATE vp_fwhost vp_fwhost_ini vp_hal_linux vp_hal_cli m)
target_compile_options(vp-fw PRIVATE ${VP_WARNINGS})
set_target_properties(vp-fw PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
