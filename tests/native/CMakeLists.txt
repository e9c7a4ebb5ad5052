# Native GoogleTest suite for the portable firmware core: one executable,
# every tests/native/test_*.cpp, each TEST registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB NATIVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(native_tests ${NATIVE_TESTS})
target_link_libraries(native_tests PRIVATE hexcore GTest::gtest_main)
if(TARGET hexhal_native)
  target_link_libraries(native_tests PRIVATE hexhal_native)
endif()
if(TARGET vax12)
  target_link_libraries(native_tests PRIVATE vax12)
endif()
target_compile_definitions(native_tests PRIVATE
  HEXAPOD_ROOT="${HEXAPOD_ROOT}" HEXAPOD_ROBOT="${HEXAPOD_ROBOT}")
gtest_discover_tests(native_tests DISCOVERY_TIMEOUT 60)
