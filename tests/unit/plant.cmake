# the plant's host runner (vp_prun) in process over the in-memory bus, controller as its peer
if(NOT TARGET PkgConfig::CMOCKA)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
endif()
if(TARGET vp_prun AND TARGET vp_fwhost AND TARGET vp_hal_mem)
  vp_cmocka_test(unit.prun ${CMAKE_CURRENT_LIST_DIR}/test_prun.c unit 120 vp_prun vp_fwhost vp_hal_mem)
endif()
