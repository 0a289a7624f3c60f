# vp-tune: closed-loop scenario sets, gain search, shards; included by tools/CMakeLists.txt
find_library(VP_NLOPT_LIB nlopt)
find_path(VP_NLOPT_INC nlopt.h)
if(TARGET vp_fwhost_ini AND TARGET vp_pnode AND VP_NLOPT_LIB AND VP_NLOPT_INC)
  add_executable(vp-tune ${CMAKE_CURRENT_LIST_DIR}/vp-tune.c ${CMAKE_CURRENT_LIST_DIR}/tune/scen.c
                         ${CMAKE_CURRENT_LIST_DIR}/tune/run.c ${CMAKE_CURRENT_LIST_DIR}/tune/pool.c
                         ${CMAKE_CURRENT_LIST_DIR}/tune/out.c ${CMAKE_CURRENT_LIST_DIR}/tune/search.c)
  target_include_directories(vp-tune PRIVATE ${CMAKE_CURRENT_LIST_DIR} ${VP_NLOPT_INC})
  target_link_libraries(vp-tune PRIVATE vp_fwhost vp_fwhost_ini vp_pnode vp_params_load vp_hal_cli
                                        ${VP_NLOPT_LIB} m)
  target_compile_options(vp-tune PRIVATE ${VP_WARNINGS})
  set_target_properties(vp-tune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
elseif(NOT VP_NLOPT_LIB)
  message(STATUS "vp-tune: libnlopt-dev not found, vp-tune not built")
endif()
