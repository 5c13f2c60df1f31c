# The engine: a pure library (no I/O, no threads, no global state). Depends on Eigen only.
# Reference data (engine/environment/data, copied from shared/data with provenance) is embedded
# as text in generated sources; models parse it when they are built.
set(ORBITLAB_ENGINE_GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)
function(orbitlab_embed_text source symbol output)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${source})
  file(READ ${source} text)
  file(CONFIGURE OUTPUT ${output} CONTENT
"// Generated from ${source} by engine/CMakeLists.txt; do not edit.
#include <string_view>
namespace orbitlab::environment {
extern const std::string_view ${symbol};
const std::string_view ${symbol} = R\"orbitlab_data(@text@)orbitlab_data\";
}  // namespace orbitlab::environment
" @ONLY)
endfunction()
set(ORBITLAB_ENGINE_DATA ${CMAKE_CURRENT_SOURCE_DIR}/environment/data)
orbitlab_embed_text(${ORBITLAB_ENGINE_DATA}/earth_gravity_egm96_n70.csv
  kEgm96CoefficientsCsv ${ORBITLAB_ENGINE_GEN}/egm96_data.cpp)
orbitlab_embed_text(${ORBITLAB_ENGINE_DATA}/gost_r_25645_166_2004_coefficients.csv
  kGostCoefficientsCsv ${ORBITLAB_ENGINE_GEN}/gost_coefficients_data.cpp)
orbitlab_embed_text(${ORBITLAB_ENGINE_DATA}/gost_r_25645_166_2004_table1_A_doy.csv
  kGostSemiannualCsv ${ORBITLAB_ENGINE_GEN}/gost_semiannual_data.cpp)
orbitlab_embed_text(${ORBITLAB_ENGINE_DATA}/gost_r_25645_166_2004_tableA1_ap_kp.csv
  kGostApKpCsv ${ORBITLAB_ENGINE_GEN}/gost_ap_kp_data.cpp)
orbitlab_embed_text(${ORBITLAB_ENGINE_DATA}/density_exponential_vallado.csv
  kExponentialAtmosphereCsv ${ORBITLAB_ENGINE_GEN}/exponential_atmosphere_data.cpp)
# NRLMSISE-00: one table per file (data/nrlmsise00/README.md); sam.csv is read by no model function.
set(ORBITLAB_NRLMSISE00_SOURCES)
foreach(table pt ps pd pdl ptm pdm ptl pma pavgm zn1 zn2 zn3 alpha altl)
  string(SUBSTRING ${table} 0 1 first)
  string(TOUPPER ${first} first)
  string(SUBSTRING ${table} 1 -1 rest)
  orbitlab_embed_text(${ORBITLAB_ENGINE_DATA}/nrlmsise00/${table}.csv
    kNrlmsise00${first}${rest}Csv ${ORBITLAB_ENGINE_GEN}/nrlmsise00_${table}_data.cpp)
  list(APPEND ORBITLAB_NRLMSISE00_SOURCES ${ORBITLAB_ENGINE_GEN}/nrlmsise00_${table}_data.cpp)
endforeach()

add_library(orbitlab_engine STATIC
  attitude/averaging.cpp
  attitude/full_model.cpp
  attitude/control_law.cpp
  attitude/gyrostat.cpp
  attitude/linear_analysis.cpp
  attitude/passive_search.cpp
  core/time.cpp
  core/frames.cpp
  core/inertial_frames.cpp
  environment/ephemeris.cpp
  environment/gravity.cpp
  environment/spherical_harmonics.cpp
  ${ORBITLAB_ENGINE_GEN}/egm96_data.cpp
  ${ORBITLAB_ENGINE_GEN}/gost_coefficients_data.cpp
  ${ORBITLAB_ENGINE_GEN}/gost_semiannual_data.cpp
  ${ORBITLAB_ENGINE_GEN}/gost_ap_kp_data.cpp
  ${ORBITLAB_ENGINE_GEN}/exponential_atmosphere_data.cpp
  ${ORBITLAB_NRLMSISE00_SOURCES}
  environment/atmosphere.cpp
  environment/csv_text.cpp
  environment/nrlmsise00.cpp
  integrate/adaptive.cpp
  orbit/force_model.cpp
  orbit/greenwich_track.cpp
  orbit/acceleration_model.cpp
  core/kepler.cpp
  relative/inspection.cpp
  relative/monte_carlo.cpp
  relative/passive_flight.cpp
  relative/perturbations.cpp
  relative/continuous_control.cpp
  relative/impulse_correction.cpp
  scenario/attitude_analysis.cpp
  scenario/attitude_scenario.cpp
  scenario/inspection_scenario.cpp
  scenario/inspection/common.cpp
  scenario/inspection/design.cpp
  scenario/inspection/passive.cpp
  scenario/inspection/monte_carlo.cpp
  scenario/inspection/perturbation_sweep.cpp
  scenario/inspection/continuous_control.cpp
  scenario/inspection/impulse_maintenance.cpp
  scenario/units.cpp
  scenario/run.cpp
  scenario/validation.cpp
  scenario/orbit_scenario.cpp)
target_include_directories(orbitlab_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(orbitlab_engine PUBLIC Eigen3::Eigen PRIVATE Boost::headers)
# The gravity recursion is the engine's hottest loop (issue target: 16x16 in <= 1 us).
set_source_files_properties(environment/spherical_harmonics.cpp PROPERTIES COMPILE_OPTIONS -O3)
