# Benchmarks (see bench/README.md).
#   avr tree:    every bench/avr_<name>.c becomes bench/bench_<name>.elf,
#                linked with bench/lib (benchlib, baselines) and the core.
#   native tree: bench/simrun, the simavr runner for those ELFs.
if(CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  # The core as an archive: a bench links only the modules it calls.
  add_library(bench_core STATIC ${CORE_SOURCES})
  add_dependencies(bench_core robot_config)
  target_include_directories(bench_core PUBLIC ${CORE_INCLUDES})
  target_compile_options(bench_core PRIVATE ${HEXAPOD_WARNINGS})

  file(GLOB BENCH_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.c)
  add_library(benchlib STATIC ${BENCH_LIB_SOURCES})
  add_dependencies(benchlib robot_config)
  target_include_directories(benchlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/lib ${CORE_INCLUDES})
  target_compile_options(benchlib PRIVATE ${HEXAPOD_WARNINGS})

  file(GLOB BENCH_PROGRAMS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/avr_*.c)
  foreach(src ${BENCH_PROGRAMS})
    get_filename_component(stem ${src} NAME_WE)
    string(REGEX REPLACE "^avr_" "" name ${stem})
    add_executable(bench_${name}.elf ${src})
    target_compile_options(bench_${name}.elf PRIVATE ${HEXAPOD_WARNINGS})
    target_link_libraries(bench_${name}.elf PRIVATE benchlib bench_core benchlib m)
  endforeach()
else()
  find_path(SIMAVR_INCLUDE_DIR sim_avr.h PATH_SUFFIXES simavr)
  find_library(SIMAVR_LIBRARY simavr)
  find_library(ELF_LIBRARY elf)
  if(SIMAVR_INCLUDE_DIR AND SIMAVR_LIBRARY AND ELF_LIBRARY)
    add_executable(simrun simrun.c)
    target_include_directories(simrun PRIVATE ${SIMAVR_INCLUDE_DIR})
    target_link_libraries(simrun PRIVATE ${SIMAVR_LIBRARY} ${ELF_LIBRARY})
    target_compile_options(simrun PRIVATE ${HEXAPOD_WARNINGS})
  else()
    message(STATUS "libsimavr not found: bench/simrun is not built")
  endif()
endif()
