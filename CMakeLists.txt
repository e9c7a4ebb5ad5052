# hexapod: one CMake project, configured twice by the Makefile:
#   build/avr     with cmake/avr-gcc.cmake -> firmware ELF/HEX, bench ELFs
#   build/native  with the host compiler   -> portable core, native tests,
#                                             virtual AX-12 and the emulator
cmake_minimum_required(VERSION 3.20)
project(hexapod C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

set(HEXAPOD_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(HEXAPOD_ROBOT ${HEXAPOD_ROOT}/shared/robot.toml CACHE FILEPATH "robot description")
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)

# The robot description becomes robot_config.h; nothing in C repeats its numbers.
set(GEN_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${GEN_DIR}/robot_config.h
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${HEXAPOD_ROOT}/host
          ${Python3_EXECUTABLE} -m hexapod.codegen --robot ${HEXAPOD_ROBOT} ${GEN_DIR}/robot_config.h
  DEPENDS ${HEXAPOD_ROBOT} ${HEXAPOD_ROOT}/host/hexapod/codegen.py ${HEXAPOD_ROOT}/host/hexapod/robot.py
  COMMENT "robot_config.h from ${HEXAPOD_ROBOT}")
add_custom_target(robot_config DEPENDS ${GEN_DIR}/robot_config.h)

set(HEXAPOD_WARNINGS -Wall -Wextra -Wshadow -Wstrict-prototypes -Werror)

file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${HEXAPOD_ROOT}/firmware/core/*.c)
set(CORE_INCLUDES ${HEXAPOD_ROOT}/firmware/core ${HEXAPOD_ROOT}/firmware/hal ${GEN_DIR})

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  add_subdirectory(firmware)
  if(EXISTS ${HEXAPOD_ROOT}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
  add_subdirectory(tests/e2e/avr)  # test programs for the emulator
else()
  enable_testing()
  add_subdirectory(firmware)
  if(EXISTS ${HEXAPOD_ROOT}/emulator/CMakeLists.txt)
    add_subdirectory(emulator)
  endif()
  if(EXISTS ${HEXAPOD_ROOT}/bench/CMakeLists.txt)
    add_subdirectory(bench)  # bench/simrun, when libsimavr is found
  endif()
  add_subdirectory(tests/native)
endif()
