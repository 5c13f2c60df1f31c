find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per layer keeps link time low on a 2-core machine.
add_executable(engine_unit_tests
  unit/engine/orbit/kepler_test.cpp
  unit/engine/environment/gravity_test.cpp
  unit/engine/scenario/orbit_scenario_test.cpp)
target_link_libraries(engine_unit_tests PRIVATE orbitlab_engine GTest::gmock GTest::gtest_main)
gtest_discover_tests(engine_unit_tests PROPERTIES LABELS unit)
