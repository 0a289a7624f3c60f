# vp-busload: worst-case bus load of the frame set; included by tools/CMakeLists.txt
add_executable(vp-busload ${CMAKE_CURRENT_LIST_DIR}/vp-busload.c)
target_link_libraries(vp-busload PRIVATE vp_proto)
target_compile_options(vp-busload PRIVATE ${VP_WARNINGS})
set_target_properties(vp-busload PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# the default set at 1 ms must stay at or under 40 % of 1 Mbit/s
add_test(NAME tools.busload COMMAND vp-busload -v)
set_tests_properties(tools.busload PROPERTIES LABELS "unit"
  PASS_REGULAR_EXPRESSION "total: (([0-9]|[1-3][0-9])\\.[0-9]|40\\.0) % of 1000000 bit/s")
# 100 us I/O period overloads the bus (exit status 1, message)
add_test(NAME tools.busload.overload COMMAND vp-busload -p 100)
set_tests_properties(tools.busload.overload PROPERTIES LABELS "unit"
  PASS_REGULAR_EXPRESSION "bus overloaded \\(384\\.2 %\\)")
# bad option: exit status 2 with a message
add_test(NAME tools.busload.badopt COMMAND vp-busload -x)
set_tests_properties(tools.busload.badopt PROPERTIES LABELS "unit"
  PASS_REGULAR_EXPRESSION "unknown option")
