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

# The REST routes as data: what the handler dispatches on and the OpenAPI generator describes.
add_library(orbitlab_rest_routes STATIC api/rest_routes.cpp)
target_include_directories(orbitlab_rest_routes PUBLIC ${PROJECT_SOURCE_DIR})

# The OpenAPI document, generated at build time from the proto's descriptors (with their
# comments) and the route table, then compiled into the server (GET /v1/openapi.json).
add_library(orbitlab_openapi STATIC api/openapi.cpp)
target_link_libraries(orbitlab_openapi PUBLIC orbitlab_rest_routes protobuf::libprotobuf nlohmann_json::nlohmann_json)
add_executable(orbitlab-openapi api/openapi_main.cpp)
target_link_libraries(orbitlab-openapi PRIVATE orbitlab_openapi)
set(ORBITLAB_DESCRIPTOR_SET ${CMAKE_CURRENT_BINARY_DIR}/generated/orbitlab.desc)
set(ORBITLAB_OPENAPI_JSON ${CMAKE_BINARY_DIR}/openapi.json)
set(ORBITLAB_OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/openapi_document.cpp)
list(TRANSFORM ORBITLAB_PROTO_FILES PREPEND ${ORBITLAB_PROTO_DIR}/ OUTPUT_VARIABLE ORBITLAB_PROTO_PATHS)
add_custom_command(OUTPUT ${ORBITLAB_DESCRIPTOR_SET}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND protobuf::protoc -I ${ORBITLAB_PROTO_DIR} --include_imports --include_source_info
          --descriptor_set_out=${ORBITLAB_DESCRIPTOR_SET} ${ORBITLAB_PROTO_FILES}
  WORKING_DIRECTORY ${ORBITLAB_PROTO_DIR}
  DEPENDS ${ORBITLAB_PROTO_PATHS}
  COMMENT "Writing the API's descriptor set")
add_custom_command(OUTPUT ${ORBITLAB_OPENAPI_JSON} ${ORBITLAB_OPENAPI_CPP}
  COMMAND orbitlab-openapi ${ORBITLAB_DESCRIPTOR_SET} ${PROJECT_VERSION} ${PROJECT_SOURCE_DIR}/clients/examples
          ${ORBITLAB_OPENAPI_JSON} ${ORBITLAB_OPENAPI_CPP}
  DEPENDS orbitlab-openapi ${ORBITLAB_DESCRIPTOR_SET} ${ORBITLAB_PRESET_FILES}
  COMMENT "Generating the OpenAPI document")
add_library(orbitlab_openapi_document STATIC ${ORBITLAB_OPENAPI_CPP})
target_include_directories(orbitlab_openapi_document PUBLIC ${PROJECT_SOURCE_DIR})

# The REST API as a function of the request (no sockets, no HTTP library): unit-tested directly.
add_library(orbitlab_rest STATIC api/rest_handler.cpp api/http_compression.cpp)
target_link_libraries(orbitlab_rest PUBLIC orbitlab_jobs orbitlab_auth orbitlab_rest_routes orbitlab_openapi_document ZLIB::ZLIB)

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
