# the user tools in tools/ that are scripts, run against real programs
if(TARGET vp-sim)
  add_test(NAME tools.vp_plot
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_plot.sh $<TARGET_FILE:vp-sim> ${CMAKE_SOURCE_DIR})
  set_tests_properties(tools.vp_plot PROPERTIES LABELS "tools" TIMEOUT 120)
endif()
if(TARGET vp-replay AND TARGET vp-loop)
  add_test(NAME tools.vp_replay
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_replay.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(tools.vp_replay PROPERTIES LABELS "tools" TIMEOUT 120)
endif()
if(TARGET vp-replay)
  add_test(NAME tools.regression_replay
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_regression_replay.sh ${CMAKE_BINARY_DIR}/bin
                   ${CMAKE_SOURCE_DIR}/tests/data)
  set_tests_properties(tools.regression_replay PROPERTIES LABELS "tools" TIMEOUT 120)
endif()
# every program and script: --help exit 0 with a usage text, a bad option exit 2 with one line
add_test(NAME tools.help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_help.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(tools.help PROPERTIES LABELS "tools" TIMEOUT 300)
# vp-mon on recorded logs: text, JSON, CSV, a growing log, bad input, the terminal view (tmux)
if(TARGET vp-mon AND TARGET vp-loop)
  add_test(NAME tools.vp_mon COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_mon.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR})
  set_tests_properties(tools.vp_mon PROPERTIES LABELS "tools" TIMEOUT 120)
  # its frame table and decoded values against protocol/vibrophase.dbc (canmatrix)
  add_test(NAME tools.vp_mon_dbc
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_mon_dbc.py
                   --dbc ${CMAKE_SOURCE_DIR}/protocol/vibrophase.dbc --bin ${CMAKE_BINARY_DIR}/bin
                   --vectors $<TARGET_FILE:proto_vectors>)
  set_tests_properties(tools.vp_mon_dbc PROPERTIES LABELS "tools;py" TIMEOUT 120
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
if(TARGET vp-tune)
  add_test(NAME tools.vp_tune COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_tune.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(tools.vp_tune PROPERTIES LABELS "tools" TIMEOUT 300)
  # the job-array script on a private single-node Slurm (slurmctld + slurmd on 127.0.0.1)
  add_test(NAME tools.vp_tune_slurm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_tune_slurm.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(tools.vp_tune_slurm PROPERTIES LABELS "tools" TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
# vp-plot fig2 and steps: the seven Fig. 2 settings from one vp-sim run, steps with markers
# and with a bus log (LOOP, CMD decoded by vp-mon)
if(TARGET vp-sim AND TARGET vp-loop AND TARGET vp-mon)
  add_test(NAME tools.vp_plot_figs
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_plot_figs.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}
                   $<TARGET_FILE:proto_vectors>)
  set_tests_properties(tools.vp_plot_figs PROPERTIES LABELS "tools" TIMEOUT 180)
endif()
# vp-orbit: synthesis verdicts, the geometry change, the figure, bad targets
if(TARGET vp-orbit)
  add_test(NAME tools.vp_orbit COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_vp_orbit.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(tools.vp_orbit PROPERTIES LABELS "tools" TIMEOUT 300)
endif()
