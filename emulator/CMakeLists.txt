# ---- virtual AX-12 servos and their bus (issue 5) ---------------------------
# `vax12`: one virtual AX-12A (vax12.c) and a bus of N of them (vbus.c), used by
# the native HAL, the native tests, the fuzz targets and the emulated robot.
add_library(vax12 STATIC vax12.c vbus.c)
target_include_directories(vax12 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(vax12 PRIVATE ${HEXAPOD_WARNINGS})
target_link_libraries(vax12 PUBLIC m)
set_target_properties(vax12 PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The PC HAL's bus is wired to these servos; its test hooks
# (firmware/native/hal_native*.h) are for the native tests.
if(TARGET hexhal_native)
  target_include_directories(hexhal_native PUBLIC ${HEXAPOD_ROOT}/firmware/native)
  target_link_libraries(hexhal_native PUBLIC vax12)
endif()
# The ctypes library (libhexcore.so) must load with every symbol resolved:
# the core's bus driver calls the HAL, so it carries the PC HAL and servos too.
file(GLOB VAX12_NATIVE_HAL CONFIGURE_DEPENDS ${HEXAPOD_ROOT}/firmware/native/*.c)
if(TARGET hexcore_shared AND VAX12_NATIVE_HAL)
  target_sources(hexcore_shared PRIVATE ${VAX12_NATIVE_HAL} vax12.c vbus.c)
  target_include_directories(hexcore_shared PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(hexcore_shared PRIVATE m)
endif()
# ---- end of the virtual servos block -----------------------------------------

# ---- hexapod_emu: the firmware ELF on simavr, USART1 on the virtual servos --
# (the application engineer's block: keep it after the vax12 block above)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SIMAVR REQUIRED IMPORTED_TARGET simavr)
find_library(LIBELF elf REQUIRED)
add_executable(hexapod_emu ${CMAKE_CURRENT_SOURCE_DIR}/hexapod_emu.c)
add_dependencies(hexapod_emu robot_config)
target_include_directories(hexapod_emu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${GEN_DIR})
target_compile_options(hexapod_emu PRIVATE -Wall -Wextra -Wshadow -Werror)
target_link_libraries(hexapod_emu PRIVATE vax12 PkgConfig::SIMAVR ${LIBELF})
set_target_properties(hexapod_emu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/emulator)
# ---- end hexapod_emu ----------------------------------------------------------
