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

# Sanitizers of the test builds. ASan cannot run inside User-Mode Linux (its
# fixed shadow range does not fit UML's address space), so the HIL tests, which
# run there, are built in their own preset with UBSan only.
set(VP_SANITIZERS "" CACHE STRING "comma list for -fsanitize=, e.g. address,undefined")
option(VP_SANITIZE "Shorthand for VP_SANITIZERS=address,undefined" OFF)
if(VP_SANITIZE AND VP_SANITIZERS STREQUAL "")
  set(VP_SANITIZERS "address,undefined")
endif()
# Fuzzing (preset "fuzz", clang): every object instrumented for libFuzzer; tests/fuzz links the
# harnesses with -fsanitize=fuzzer (tests/fuzz/README.md)
option(VP_FUZZ "Build the fuzz harnesses for libFuzzer (clang only)" OFF)
option(VP_FIRMWARE_ONLY "Build only the portable libraries: protocol, firmware core, plant model (cross builds)" OFF)

set(VP_WARNINGS -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes)

if(NOT VP_SANITIZERS STREQUAL "")
  add_compile_options(-fsanitize=${VP_SANITIZERS} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${VP_SANITIZERS})
endif()
if(VP_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VP_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# HIL tests (over vcan, maybe inside UML) only where the binaries can run there
if(VP_SANITIZERS MATCHES "address")
  set(VP_HIL OFF)
else()
  set(VP_HIL ON)
endif()

# portable, pure libraries (also in the cross builds)
add_subdirectory(common)
add_subdirectory(protocol)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/core/CMakeLists.txt)
  add_subdirectory(firmware/core)
endif()
add_subdirectory(plant/model)

# the STM32F405 image (hal/mcu + firmware/mcu) in the Cortex-M cross build
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "arm")
  add_subdirectory(hal/mcu)
  add_subdirectory(firmware/mcu)
endif()

if(VP_FIRMWARE_ONLY)
  return()
endif()

find_package(PkgConfig REQUIRED)
enable_testing()

foreach(dir hal plant/config plant/node plant/sim)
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
