# Test programs for the emulator itself (tests/e2e/test_emulator_avr.py):
# every emutest_<name>.c becomes emutest_<name>.elf in this folder of the avr
# tree. They check simavr behaviour that the firmware relies on.
file(GLOB EMUTEST_PROGRAMS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/emutest_*.c)
foreach(src ${EMUTEST_PROGRAMS})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(${stem}.elf ${src})
  target_compile_options(${stem}.elf PRIVATE ${HEXAPOD_WARNINGS})
endforeach()
