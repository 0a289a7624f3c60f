# Plant parameters from and to text, from the one table of plant/model (vp/params.h):
#   vp_params_text  KEY=VALUE parsing, messages, presets by name, lists and docs (no files)
#   vp_params_load  INI files (inih) + overrides -> vp_params_t, shared by every plant program
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
add_library(vp_params_text STATIC params_text.c params_doc.c)
target_include_directories(vp_params_text PUBLIC include)
target_link_libraries(vp_params_text PUBLIC vp_model)
target_compile_options(vp_params_text PRIVATE ${VP_WARNINGS})

add_library(vp_params_load STATIC params_load.c)
target_include_directories(vp_params_load PUBLIC include)
target_link_libraries(vp_params_load PUBLIC vp_params_text vp_model vp_hal_cli PkgConfig::INIH)
target_compile_options(vp_params_load PRIVATE ${VP_WARNINGS})
