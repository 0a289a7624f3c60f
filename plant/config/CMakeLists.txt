# Parameter loading (inih): files and overrides -> vp_params_t. Depends on the model only.
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
add_library(vp_params_load STATIC params_load.c)
target_include_directories(vp_params_load PUBLIC include)
target_link_libraries(vp_params_load PUBLIC vp_model PkgConfig::INIH)
target_compile_options(vp_params_load PRIVATE ${VP_WARNINGS})
