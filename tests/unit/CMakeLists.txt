# a cmocka test program: vp_cmocka_test(TEST_NAME SOURCE LABEL TIMEOUT_S LIBS...), built with
# the project's warnings and registered with ctest
function(vp_cmocka_test name src label timeout)
  get_filename_component(exe ${src} NAME_WE)
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE ${ARGN} PkgConfig::CMOCKA m)
  target_compile_options(${exe} PRIVATE ${VP_WARNINGS})
  add_test(NAME ${name} COMMAND ${exe})
  set_tests_properties(${name} PROPERTIES LABELS "${label}" TIMEOUT ${timeout})
endfunction()

# each component registers its unit tests in a <component>.cmake fragment
file(GLOB _frag ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_frag})
  include(${f})
endforeach()
