# vp-mon: the bus decoded (terminal view with ncurses, text, JSON, CSV); included by
# tools/CMakeLists.txt. Debian libncurses-dev (tools/debian-packages.txt).
if(TARGET vp_hal_linux AND TARGET vp_hal_cli)
  pkg_check_modules(NCURSESW REQUIRED IMPORTED_TARGET ncursesw)
  add_executable(vp-mon ${CMAKE_CURRENT_LIST_DIR}/vp-mon.c ${CMAKE_CURRENT_LIST_DIR}/mon/mon.c
                        ${CMAKE_CURRENT_LIST_DIR}/mon/mon_table.c
                        ${CMAKE_CURRENT_LIST_DIR}/mon/mon_text.c
                        ${CMAKE_CURRENT_LIST_DIR}/mon/mon_tui.c)
  target_include_directories(vp-mon PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(vp-mon PRIVATE vp_hal_linux vp_hal_cli vp_proto PkgConfig::NCURSESW)
  target_compile_options(vp-mon PRIVATE ${VP_WARNINGS})
  set_target_properties(vp-mon PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
