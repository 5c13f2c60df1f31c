# The engine: a pure library (no I/O, no threads, no global state). Depends on Eigen only.
add_library(orbitlab_engine STATIC
  core/time.cpp
  core/frames.cpp
  environment/gravity.cpp
  orbit/kepler.cpp
  scenario/run.cpp
  scenario/orbit_scenario.cpp)
target_include_directories(orbitlab_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(orbitlab_engine PUBLIC Eigen3::Eigen)
