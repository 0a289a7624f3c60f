# vp_common: header-only shared constants and helpers (vp/vpmath.h, vp/hex.h). Pure, libm only;
# every library and program may link it, the firmware core and the MCU image too.
add_library(vp_common INTERFACE)
target_include_directories(vp_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
