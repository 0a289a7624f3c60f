# HAL: the seams between the pure libraries and the world (CAN, clock, logs).
#   vp_hal        common code of every backend, CAN flight recorder, slcan codec (pure)
#   vp_hal_mem    in-memory CAN bus (pure, no OS calls)
#   vp_hal_linux  SocketCAN raw sockets + libsocketcan link control, POSIX clock, candump log file
#   vp_hal_cli    command line of the host programs: stop signals, "-" outputs, option numbers
# GLOBAL: vp_uml_executable() links it from other directories
pkg_check_modules(SOCKETCAN REQUIRED IMPORTED_TARGET GLOBAL libsocketcan)

add_library(vp_hal STATIC common/can_common.c common/canring.c common/slcan.c)
target_include_directories(vp_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(vp_hal PUBLIC vp_proto)
target_compile_options(vp_hal PRIVATE ${VP_WARNINGS})

add_library(vp_hal_mem STATIC mem/membus.c)
target_include_directories(vp_hal_mem PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(vp_hal_mem PUBLIC vp_hal vp_proto)
target_compile_options(vp_hal_mem PRIVATE ${VP_WARNINGS})

set(VP_HAL_LINUX_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/linux/socketcan.c
  ${CMAKE_CURRENT_SOURCE_DIR}/linux/socketcan_link.c
  ${CMAKE_CURRENT_SOURCE_DIR}/linux/clock_posix.c
  ${CMAKE_CURRENT_SOURCE_DIR}/linux/canlog_file.c)
add_library(vp_hal_linux STATIC ${VP_HAL_LINUX_SOURCES})
target_include_directories(vp_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(vp_hal_linux PUBLIC vp_hal vp_proto PkgConfig::SOCKETCAN)
target_compile_options(vp_hal_linux PRIVATE ${VP_WARNINGS})

set(VP_HAL_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/linux/cli.c ${CMAKE_CURRENT_SOURCE_DIR}/linux/cli_opts.c)
add_library(vp_hal_cli STATIC ${VP_HAL_CLI_SOURCES})
target_include_directories(vp_hal_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(vp_hal_cli PRIVATE ${VP_WARNINGS})

# vp_uml_executable(<name> <sources>... [LIBS <libs>...])
# A program meant to run inside tools/vcan-run (User-Mode Linux), linked with
# vp_hal_linux, vp_hal_mem, vp_hal_cli and vp_proto. AddressSanitizer cannot
# run under UML (see tools/vcan-run --help), so with VP_SANITIZE the program is
# built from the sources of those libraries with UBSan only, instead of linking
# the ASan-instrumented archives.
set(VP_HAL_UML_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/common/can_common.c
  ${CMAKE_CURRENT_SOURCE_DIR}/common/canring.c
  ${CMAKE_CURRENT_SOURCE_DIR}/mem/membus.c
  ${VP_HAL_LINUX_SOURCES}
  ${VP_HAL_CLI_SOURCES}
  CACHE INTERNAL "HAL sources compiled into UML programs")
set(VP_HAL_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
function(vp_uml_executable name)
  cmake_parse_arguments(U "" "" "LIBS" ${ARGN})
  add_executable(${name} ${U_UNPARSED_ARGUMENTS})
  target_compile_options(${name} PRIVATE ${VP_WARNINGS})
  if(NOT VP_SANITIZE)
    target_link_libraries(${name} PRIVATE vp_hal_linux vp_hal_mem vp_hal_cli ${U_LIBS})
    return()
  endif()
  get_target_property(_psrc vp_proto SOURCES)
  get_target_property(_pdir vp_proto SOURCE_DIR)
  get_target_property(_pinc vp_proto INTERFACE_INCLUDE_DIRECTORIES)
  set(_abs)
  foreach(s ${_psrc})
    if(IS_ABSOLUTE ${s})
      list(APPEND _abs ${s})
    else()
      list(APPEND _abs ${_pdir}/${s})
    endif()
  endforeach()
  target_sources(${name} PRIVATE ${_abs} ${VP_HAL_UML_SOURCES})
  target_include_directories(${name} PRIVATE ${VP_HAL_DIR}/include ${VP_HAL_DIR}/common ${_pinc})
  target_link_libraries(${name} PRIVATE PkgConfig::SOCKETCAN ${U_LIBS})
  foreach(prop COMPILE_OPTIONS LINK_OPTIONS)
    get_target_property(_o ${name} ${prop})
    if(_o)
      list(TRANSFORM _o REPLACE "-fsanitize=address,undefined" "-fsanitize=undefined")
      list(TRANSFORM _o REPLACE "-fsanitize=address" "-fsanitize=undefined")
      set_target_properties(${name} PROPERTIES ${prop} "${_o}")
    endif()
  endforeach()
endfunction()
