# HIL: the SocketCAN backend against the kernel CAN stack, inside tools/vcan-run
# (User-Mode Linux with vcan0 on hosts whose kernel has no CAN).
if(NOT TARGET PkgConfig::CMOCKA)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
endif()
get_filename_component(_vp_root ${CMAKE_CURRENT_LIST_DIR}/../.. ABSOLUTE)
# built without ASan (UML cannot run it), see vp_uml_executable in hal/CMakeLists.txt
vp_uml_executable(test_socketcan ${CMAKE_CURRENT_LIST_DIR}/test_socketcan.c LIBS PkgConfig::CMOCKA)
target_include_directories(test_socketcan PRIVATE ${_vp_root}/tests/fixture)
add_test(NAME hil.socketcan
         COMMAND ${_vp_root}/tools/vcan-run -i vcan0 -- $<TARGET_FILE:test_socketcan>)
set_tests_properties(hil.socketcan PROPERTIES ${VP_VCAN_LOCK} LABELS "hil" TIMEOUT 300)
