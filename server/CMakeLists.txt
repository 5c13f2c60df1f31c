# Presets: clients/examples/*.json compiled in, so the server reads nothing outside its data
# directory at run time. Re-configures when an example changes.
file(GLOB ORBITLAB_PRESET_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/clients/examples/*.json)
list(SORT ORBITLAB_PRESET_FILES)
# CONFIGURE_DEPENDS notices added or removed files only; an edited one must re-configure too.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ORBITLAB_PRESET_FILES})
set(ORBITLAB_PRESET_ENTRIES "")
foreach(preset_file IN LISTS ORBITLAB_PRESET_FILES)
  get_filename_component(preset_name ${preset_file} NAME_WE)
  file(READ ${preset_file} preset_json)
  string(APPEND ORBITLAB_PRESET_ENTRIES "    {\"${preset_name}\", R\"orbitlab_json(${preset_json})orbitlab_json\"},\n")
endforeach()
set(ORBITLAB_PRESETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/presets_data.cpp)
file(CONFIGURE OUTPUT ${ORBITLAB_PRESETS_CPP} CONTENT
"// Generated from clients/examples/*.json by server/CMakeLists.txt; do not edit.
#include <string>
#include <utility>
#include <vector>
namespace orbitlab::server {
extern const std::vector<std::pair<std::string, std::string>> kBuiltInPresetSources;
const std::vector<std::pair<std::string, std::string>> kBuiltInPresetSources = {
@ORBITLAB_PRESET_ENTRIES@};
}  // namespace orbitlab::server
" @ONLY)

# Jobs, store and streaming: no HTTP here.
add_library(orbitlab_jobs STATIC
  store/job_store.cpp
  store/sqlite_job_store.cpp
  store/schema_migration.cpp
  jobs/job_channel.cpp
  jobs/job_manager.cpp
  jobs/job_watch.cpp
  jobs/task_pool.cpp
  jobs/scenario_runner.cpp
  jobs/job_kinds.cpp
  jobs/unit_codec.cpp
  jobs/kinds/orbit_kind.cpp
  jobs/kinds/attitude_kind.cpp
  jobs/kinds/attitude_analysis_kind.cpp
  jobs/kinds/inspection_kind.cpp
  util/metrics.cpp
  api/json_mapping.cpp
  api/sample_json.cpp
  api/result_export.cpp
  presets.cpp
  ${ORBITLAB_PRESETS_CPP})
target_include_directories(orbitlab_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(orbitlab_jobs PUBLIC orbitlab_engine orbitlab_proto orbitlab_store_proto SQLite::SQLite3
  spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads)

# The PostgreSQL job store (#15): its own library, so that only the server and its tests link
# libpqxx (the fuzz targets and the unit tests of everything else do not).
add_library(orbitlab_store_postgres STATIC store/postgres_job_store.cpp store/store_import.cpp)
target_link_libraries(orbitlab_store_postgres PUBLIC orbitlab_jobs PkgConfig::PQXX)

# Access tokens, rate limits: what both transports admit (no HTTP, no gRPC here).
add_library(orbitlab_auth STATIC auth/access_tokens.cpp)
target_include_directories(orbitlab_auth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(orbitlab_auth PUBLIC orbitlab_proto OpenSSL::Crypto nlohmann_json::nlohmann_json)

# The REST API as a function of the request (no sockets, no HTTP library): unit-tested directly.
add_library(orbitlab_rest STATIC api/rest_handler.cpp api/http_compression.cpp)
target_link_libraries(orbitlab_rest PUBLIC orbitlab_jobs orbitlab_auth ZLIB::ZLIB)

# Transports: gRPC service, REST gateway, static files, configuration.
add_library(orbitlab_api STATIC
  api/grpc_service.cpp
  api/rest_gateway.cpp
  config.cpp
  server.cpp)
target_link_libraries(orbitlab_api PUBLIC orbitlab_rest orbitlab_store_postgres Boost::headers OpenSSL::SSL gRPC::grpc++
  gRPC::grpc++_reflection CLI11::CLI11)
target_compile_definitions(orbitlab_api PRIVATE
  BOOST_BEAST_USE_STD_STRING_VIEW BOOST_ASIO_NO_DEPRECATED
  ORBITLAB_DEFAULT_WEB_ROOT="${CMAKE_BINARY_DIR}/dashboard")

add_executable(orbitlab-server main.cpp)
target_link_libraries(orbitlab-server PRIVATE orbitlab_api)
set_target_properties(orbitlab-server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
