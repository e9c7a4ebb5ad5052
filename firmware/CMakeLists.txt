# Portable core + HAL implementation for the target this tree is built for.

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  file(GLOB AVR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/avr/*.c)
  add_executable(hexapod.elf ${CORE_SOURCES} ${AVR_SOURCES})
  add_dependencies(hexapod.elf robot_config)
  target_include_directories(hexapod.elf PRIVATE ${CORE_INCLUDES})
  target_compile_options(hexapod.elf PRIVATE ${HEXAPOD_WARNINGS})
  target_link_options(hexapod.elf PRIVATE -Wl,-Map,${CMAKE_BINARY_DIR}/hexapod.map)
  # Flash (issue 6 budget): link-time optimisation across the whole program,
  # shared register save/restore routines and relaxed calls/jumps: about
  # 4.5 KB less (-mcall-prologues is 2 KB of it, for ~1.5 % more cycles per
  # control frame). The bench ELFs keep the plain flags (their cycle counts
  # compare code, not link settings).
  option(HEXAPOD_AVR_LTO "firmware ELF with -flto -mcall-prologues --relax" ON)
  if(HEXAPOD_AVR_LTO)
    # Inlining only of the tiniest functions, X kept as a plain pointer and
    # loop invariants left in place: about 1.4 KB less flash, ~1.5 % more
    # cycles per app frame (bench/40_app.sh).
    # One list for CMake and PlatformIO (tools/pio_codegen.py reads it too).
    file(STRINGS ${HEXAPOD_ROOT}/cmake/avr_size_flags.txt AVR_SIZE_FLAGS)
    target_compile_options(hexapod.elf PRIVATE ${AVR_SIZE_FLAGS})
    target_link_options(hexapod.elf PRIVATE ${AVR_SIZE_FLAGS} -Os -Wl,--relax)
  endif()
  set_target_properties(hexapod.elf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

  # Budgets: flash is what the 2 KB bootloader leaves (the board's limit,
  # also PlatformIO's); the project's own budget (issue 6) is half of it, and
  # this build fails above it, so that growth is noticed when it happens.
  # Static RAM (.data + .bss) leaves half of the 4 KB SRAM to the stack.
  set(FLASH_MAX_BYTES 63488 CACHE STRING "application flash the board takes")
  set(FLASH_BUDGET_BYTES 32768 CACHE STRING "the project's flash budget (<= FLASH_MAX_BYTES)")
  set(RAM_MAX_BYTES 2048 CACHE STRING "static RAM budget (.data + .bss)")
  add_custom_command(TARGET hexapod.elf POST_BUILD
    COMMAND ${CMAKE_OBJCOPY} -O ihex -R .eeprom hexapod.elf hexapod.hex
    COMMAND ${CMAKE_SIZE} --format=avr --mcu=${AVR_MCU} hexapod.elf
    COMMAND ${Python3_EXECUTABLE} ${HEXAPOD_ROOT}/tools/avr_size_check.py hexapod.elf
            --flash-max ${FLASH_BUDGET_BYTES} --ram-max ${RAM_MAX_BYTES}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    BYPRODUCTS ${CMAKE_BINARY_DIR}/hexapod.hex)
else()
  # The portable core for native tests (static) and for ctypes from pytest (shared).
  add_library(hexcore STATIC ${CORE_SOURCES})
  add_dependencies(hexcore robot_config)
  target_include_directories(hexcore PUBLIC ${CORE_INCLUDES})
  target_compile_options(hexcore PRIVATE ${HEXAPOD_WARNINGS})
  set_target_properties(hexcore PROPERTIES POSITION_INDEPENDENT_CODE ON)

  add_library(hexcore_shared SHARED ${CORE_SOURCES})
  add_dependencies(hexcore_shared robot_config)
  target_include_directories(hexcore_shared PUBLIC ${CORE_INCLUDES})
  target_compile_options(hexcore_shared PRIVATE ${HEXAPOD_WARNINGS})
  set_target_properties(hexcore_shared PROPERTIES OUTPUT_NAME hexcore)

  file(GLOB NATIVE_HAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/*.c)
  if(NATIVE_HAL_SOURCES)
    add_library(hexhal_native STATIC ${NATIVE_HAL_SOURCES})
    target_include_directories(hexhal_native PUBLIC ${CORE_INCLUDES} ${HEXAPOD_ROOT}/emulator)
    target_compile_options(hexhal_native PRIVATE ${HEXAPOD_WARNINGS})
    add_dependencies(hexhal_native robot_config)
  endif()
endif()
