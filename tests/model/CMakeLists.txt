pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
foreach(t presets numerics drive synth)
  add_executable(test_model_${t} test_${t}.c)
  target_compile_options(test_model_${t} PRIVATE ${VP_WARNINGS})
  target_link_libraries(test_model_${t} PRIVATE vp_model vp_params_text PkgConfig::CMOCKA m)
  add_test(NAME model.${t} COMMAND test_model_${t})
  set_tests_properties(model.${t} PROPERTIES LABELS "model" TIMEOUT 600)
endforeach()

# vp-sim command line: a bad parameter exits non-zero (2) with a message naming it; a summary works
if(TARGET vp-sim)
  add_test(NAME model.sim_bad_param COMMAND vp-sim --set m1=-1 --duration 0.1)
  set_tests_properties(model.sim_bad_param PROPERTIES LABELS "model" WILL_FAIL TRUE)
  add_test(NAME model.sim_summary COMMAND vp-sim --preset circle --duration 3 --set init=steady --summary)
  set_tests_properties(model.sim_summary PROPERTIES LABELS "model"
    PASS_REGULAR_EXPRESSION "\"axis_ratio\":0\\.99")
endif()
if(TARGET vp-sim)
  add_test(NAME model.sim_config
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_sim_config.sh $<TARGET_FILE:vp-sim> ${CMAKE_SOURCE_DIR})
  set_tests_properties(model.sim_config PROPERTIES LABELS "model" TIMEOUT 120)
endif()
if(TARGET vp-sim)
  add_test(NAME model.params_doc
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_params_doc.sh $<TARGET_FILE:vp-sim> ${CMAKE_SOURCE_DIR})
  set_tests_properties(model.params_doc PROPERTIES LABELS "model" TIMEOUT 60)
endif()
