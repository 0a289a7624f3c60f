cmake_minimum_required(VERSION 3.20)
project(vibrophase VERSION 0.1.0 LANGUAGES C)

# Data flow, one folder each:   plant  <->  protocol (frames, DBC)  <->  firmware
#                                  \________ hal (CAN / clock / log) ________/
# Pure libraries (no I/O): plant/model, protocol, firmware/core.
# Thin programs bind them to a transport and a clock: plant/node, firmware/host, tools.

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VP_SANITIZE "Build with ASan/UBSan" OFF)
option(VP_FIRMWARE_ONLY "Build only the portable firmware core (cross builds)" OFF)

set(VP_WARNINGS -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes)

if(VP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# portable, pure libraries
add_subdirectory(protocol)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/core/CMakeLists.txt)
  add_subdirectory(firmware/core)
endif()

if(VP_FIRMWARE_ONLY)
  return()
endif()

find_package(PkgConfig REQUIRED)
enable_testing()

foreach(dir plant/model hal plant/config plant/node plant/sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(TARGET vp_fw)
  add_subdirectory(firmware/host)
endif()
foreach(dir tools tests)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
