# Python cross-checks of the protocol (DBC with canmatrix, candump log with python-can).
# Debian's python3-canmatrix / python3-can live in the system interpreter.
set(VP_SYS_PYTHON /usr/bin/python3)

add_executable(proto_vectors ${CMAKE_CURRENT_LIST_DIR}/proto_vectors.c)
target_link_libraries(proto_vectors PRIVATE vp_proto)
target_compile_options(proto_vectors PRIVATE ${VP_WARNINGS})

set(_proto_root ${CMAKE_CURRENT_LIST_DIR}/../..)
add_test(NAME py.dbc
  COMMAND ${VP_SYS_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_dbc.py
          --dbc ${_proto_root}/protocol/vibrophase.dbc --vectors $<TARGET_FILE:proto_vectors>)
add_test(NAME py.canlog
  COMMAND ${VP_SYS_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_canlog.py
          --vectors $<TARGET_FILE:proto_vectors>)
set_tests_properties(py.dbc py.canlog PROPERTIES LABELS "unit;py" TIMEOUT 120
  ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# the plant against an independent numpy solution of the paper's equations (harmonic balance)
if(TARGET vp-sim)
  add_test(NAME py.paper_reference
    COMMAND ${VP_SYS_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_paper_reference.py $<TARGET_FILE:vp-sim>)
  set_tests_properties(py.paper_reference PROPERTIES LABELS "model;py" TIMEOUT 300
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
