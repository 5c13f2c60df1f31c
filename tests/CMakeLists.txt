find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per layer keeps link time low on a 2-core machine.
add_executable(engine_unit_tests
  unit/engine/core/time_test.cpp
  unit/engine/core/frames_test.cpp
  unit/engine/core/inertial_frames_test.cpp
  unit/engine/integrate/integrators_test.cpp
  unit/engine/core/kepler_test.cpp
  unit/engine/orbit/force_model_test.cpp
  unit/engine/orbit/acceleration_model_test.cpp
  unit/engine/environment/atmosphere_test.cpp
  unit/engine/environment/nrlmsise00_test.cpp
  unit/engine/environment/ephemeris_test.cpp
  unit/engine/environment/gravity_test.cpp
  unit/engine/environment/spherical_harmonics_test.cpp
  unit/engine/scenario/orbit_scenario_test.cpp
  unit/engine/scenario/attitude_analysis_test.cpp
  unit/engine/scenario/attitude_scenario_test.cpp
  unit/engine/scenario/inspection_scenario_test.cpp
  unit/engine/scenario/inspection/design_test.cpp
  unit/engine/scenario/inspection/passive_test.cpp
  unit/engine/scenario/inspection/monte_carlo_test.cpp
  unit/engine/scenario/inspection/perturbation_sweep_test.cpp
  unit/engine/scenario/inspection/continuous_control_test.cpp
  unit/engine/scenario/inspection/impulse_maintenance_test.cpp
  unit/engine/scenario/units_test.cpp
  unit/engine/scenario/validation_test.cpp
  unit/engine/attitude/passive_search_test.cpp
  unit/engine/attitude/control_law_test.cpp
  unit/engine/relative/inspection_test.cpp
  unit/engine/relative/passive_flight_test.cpp
  unit/engine/relative/monte_carlo_test.cpp
  unit/engine/relative/perturbations_test.cpp
  unit/engine/relative/continuous_control_test.cpp
  unit/engine/relative/impulse_correction_test.cpp)
target_link_libraries(engine_unit_tests PRIVATE orbitlab_engine GTest::gmock GTest::gtest_main)
target_compile_definitions(engine_unit_tests PRIVATE ORBITLAB_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(engine_unit_tests PROPERTIES LABELS unit)

add_executable(server_unit_tests
  unit/server/store/sqlite_job_store_test.cpp
  unit/server/store/job_store_conformance.cpp
  unit/server/store/schema_migration_test.cpp
  unit/server/jobs/job_channel_test.cpp
  unit/server/jobs/job_manager_test.cpp
  unit/server/jobs/task_pool_test.cpp
  unit/server/jobs/job_kinds_test.cpp
  unit/server/jobs/unit_codec_test.cpp
  unit/server/api/json_mapping_test.cpp
  unit/server/api/result_export_test.cpp
  unit/server/api/rest_handler_test.cpp
  unit/server/api/openapi_test.cpp
  unit/server/api/sample_json_test.cpp
  unit/server/api/http_compression_test.cpp
  unit/server/util/metrics_test.cpp
  unit/server/presets_test.cpp
  unit/server/auth/access_tokens_test.cpp)
target_link_libraries(server_unit_tests PRIVATE orbitlab_rest orbitlab_openapi GTest::gmock GTest::gtest_main)
gtest_discover_tests(server_unit_tests PROPERTIES LABELS unit)

# A real PostgreSQL 15 for the tests that need one (CTest fixture `postgres`): started once in
# the build tree, stopped after the last of them.
set(ORBITLAB_TEST_POSTGRES_DIR ${CMAKE_BINARY_DIR}/test-postgres)
add_test(NAME postgres.start COMMAND ${ORBITLAB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres.py start ${ORBITLAB_TEST_POSTGRES_DIR})
add_test(NAME postgres.stop COMMAND ${ORBITLAB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres.py stop ${ORBITLAB_TEST_POSTGRES_DIR})
set_tests_properties(postgres.start PROPERTIES FIXTURES_SETUP postgres LABELS integration TIMEOUT 120)
set_tests_properties(postgres.stop PROPERTIES FIXTURES_CLEANUP postgres LABELS integration TIMEOUT 120)

# The PostgreSQL job store: the store conformance suite and its own tests (one database each).
add_executable(postgres_store_tests
  unit/server/store/postgres_job_store_test.cpp
  unit/server/store/job_store_conformance.cpp)
target_link_libraries(postgres_store_tests PRIVATE orbitlab_store_postgres GTest::gtest)
add_test(NAME integration.postgres_store COMMAND postgres_store_tests)
set_tests_properties(integration.postgres_store PROPERTIES
  ENVIRONMENT "ORBITLAB_TEST_POSTGRES_URL_FILE=${ORBITLAB_TEST_POSTGRES_DIR}/url"
  FIXTURES_REQUIRED postgres LABELS integration TIMEOUT 300)

# Replicas on one PostgreSQL (its own server, started by the test): sharing, kill -9, SIGSTOP
# past the lease, the database away. Alone: its kill cycles and outages are timed on two cores.
add_test(NAME integration.cluster
  COMMAND ${ORBITLAB_PYTHON} -W ignore::ResourceWarning ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_cluster.py -v)
set_tests_properties(integration.cluster PROPERTIES
  ENVIRONMENT "ORBITLAB_SERVER=$<TARGET_FILE:orbitlab-server>;PYTHONPATH=${CMAKE_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/clients/python"
  LABELS integration TIMEOUT 900 RUN_SERIAL TRUE)
add_test(NAME integration.cluster_units
  COMMAND ${ORBITLAB_PYTHON} -W ignore::ResourceWarning ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_cluster_units.py -v)
set_tests_properties(integration.cluster_units PROPERTIES
  ENVIRONMENT "ORBITLAB_SERVER=$<TARGET_FILE:orbitlab-server>;PYTHONPATH=${CMAKE_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/clients/python"
  LABELS integration TIMEOUT 900 RUN_SERIAL TRUE)

# Integration: a real orbitlab-server on 127.0.0.1 with ephemeral ports, driven over REST and
# through the Python gRPC client. Debian's /usr/bin/python3 carries grpcio and protobuf.
set(ORBITLAB_TEST_ENV
  "ORBITLAB_SERVER=$<TARGET_FILE:orbitlab-server>"
  "PYTHONPATH=${CMAKE_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/clients/python"
  "ORBITLAB_BUILD_DIR=${CMAKE_BINARY_DIR}")
foreach(suite rest grpc_client restart access store_upgrade ccsds api_description python_package studies)
  add_test(NAME integration.${suite}
    COMMAND ${ORBITLAB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_${suite}.py -v)
  set_tests_properties(integration.${suite} PROPERTIES
    ENVIRONMENT "${ORBITLAB_TEST_ENV}" LABELS integration TIMEOUT 300)
endforeach()

# The Python client's offline parts (no server).
add_test(NAME clients.spec_upgrade COMMAND ${ORBITLAB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/unit/clients/test_spec_upgrade.py -v)
set_tests_properties(clients.spec_upgrade PROPERTIES ENVIRONMENT "${ORBITLAB_TEST_ENV}" LABELS unit TIMEOUT 120)

# Load: many clients at once on loopback, bounded to some seconds; prints the latency figures.
add_test(NAME load.many_clients COMMAND ${ORBITLAB_PYTHON} -W ignore::ResourceWarning ${CMAKE_CURRENT_SOURCE_DIR}/load/test_load.py -v)
# Alone (RUN_SERIAL): its latency bounds compare the server loaded by its own clients with the
# server idle, which the browser and gRPC suites running beside it on two cores would distort.
set_tests_properties(load.many_clients PROPERTIES ENVIRONMENT "${ORBITLAB_TEST_ENV}" LABELS load TIMEOUT 300 RUN_SERIAL TRUE)
# Idle, slow-header and watching connections against the HTTP front (#14 items 2, 3): alone, as
# its bounds compare latencies and a job's wall time with and without them.
add_test(NAME load.hostile_http COMMAND ${ORBITLAB_PYTHON} -W ignore::ResourceWarning ${CMAKE_CURRENT_SOURCE_DIR}/load/test_hostile_http.py -v)
set_tests_properties(load.hostile_http PROPERTIES ENVIRONMENT "${ORBITLAB_TEST_ENV}" LABELS load TIMEOUT 300 RUN_SERIAL TRUE)

find_program(NODE_EXECUTABLE node REQUIRED)

# deploy/kubernetes rendered and checked against the Kubernetes, KEDA and CloudNativePG schemas
# (npm packages of tests/deploy; offline).
add_test(NAME deploy.kubernetes COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/deploy/kubernetes.test.mjs)
set_tests_properties(deploy.kubernetes PROPERTIES LABELS unit TIMEOUT 120)

# End to end: the dashboard in Debian's headless Chromium (playwright-core from tests/e2e).
add_test(NAME e2e.dashboard
  COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/dashboard.test.mjs)
set_tests_properties(e2e.dashboard PROPERTIES
  ENVIRONMENT "ORBITLAB_SERVER=$<TARGET_FILE:orbitlab-server>;ORBITLAB_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts;PYTHONPATH=${CMAKE_BINARY_DIR}/python"
  LABELS e2e TIMEOUT 600)

# The dashboard's tick labels (web/plot_format.js) in Node.
add_test(NAME web.plot_format COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/plot_format.test.mjs)
set_tests_properties(web.plot_format PROPERTIES LABELS unit TIMEOUT 60)

# The globe: an orbit job's CZML in the dashboard's CesiumJS, no request off the loopback server.
add_test(NAME e2e.globe
  COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/globe.test.mjs)
set_tests_properties(e2e.globe PROPERTIES
  ENVIRONMENT "ORBITLAB_SERVER=$<TARGET_FILE:orbitlab-server>;ORBITLAB_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts"
  LABELS e2e TIMEOUT 300)

# The OpenAPI document validated (swagger-parser, tests/e2e's npm packages) and the API reference
# page in Chromium.
add_test(NAME e2e.api_reference
  COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/api_reference.test.mjs)
set_tests_properties(e2e.api_reference PROPERTIES
  ENVIRONMENT "ORBITLAB_SERVER=$<TARGET_FILE:orbitlab-server>" LABELS e2e TIMEOUT 180)

# Fuzzing: the libFuzzer targets of tests/fuzz, built by clang in a tree of their own
# (deploy/bootstrap.sh --tests), each run for a bounded time over its seed corpus.
# The same default as deploy/bootstrap.sh, which builds it ($ORBITLAB_FUZZ_BUILD_DIR or build-fuzz).
if(DEFINED ENV{ORBITLAB_FUZZ_BUILD_DIR})
  set(ORBITLAB_FUZZ_BUILD_DIR_DEFAULT $ENV{ORBITLAB_FUZZ_BUILD_DIR})
else()
  set(ORBITLAB_FUZZ_BUILD_DIR_DEFAULT ${PROJECT_SOURCE_DIR}/build-fuzz)
endif()
set(ORBITLAB_FUZZ_BUILD_DIR ${ORBITLAB_FUZZ_BUILD_DIR_DEFAULT} CACHE PATH "build tree of the fuzz targets")
foreach(fuzzer json_spec rest_request)
  add_test(NAME fuzz.${fuzzer}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzzer.sh
            ${ORBITLAB_FUZZ_BUILD_DIR}/tests/fuzz/${fuzzer}_fuzzer ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${fuzzer} 30)
  set_tests_properties(fuzz.${fuzzer} PROPERTIES LABELS fuzz TIMEOUT 180)
endforeach()

# Benchmarks: built with the tests, never run by CTest (timings are not assertions).
find_package(benchmark REQUIRED)
add_executable(orbit_bench bench/orbit_bench.cpp)
target_link_libraries(orbit_bench PRIVATE orbitlab_engine benchmark::benchmark)
add_executable(s0_law17_140day_bench bench/s0_law17_140day_bench.cpp)
target_link_libraries(s0_law17_140day_bench PRIVATE orbitlab_jobs)
add_executable(atmosphere_comparison bench/atmosphere_comparison.cpp)
target_link_libraries(atmosphere_comparison PRIVATE orbitlab_jobs)
add_executable(s1_campaign_bench bench/s1_campaign_bench.cpp)
target_link_libraries(s1_campaign_bench PRIVATE orbitlab_jobs)

# Validation against the seeds' published numbers (one file per seed chapter).
add_executable(validation_tests
  validation/s0_linear_analysis_test.cpp
  validation/s0_full_model_test.cpp
  validation/s1_design_test.cpp
  validation/s1_passive_flight_test.cpp
  validation/s1_monte_carlo_test.cpp
  validation/s1_perturbations_test.cpp
  validation/s1_shapes_test.cpp
  validation/s1_control_test.cpp
  validation/s1_corrections_test.cpp)
target_link_libraries(validation_tests PRIVATE orbitlab_engine GTest::gtest_main)
gtest_discover_tests(validation_tests PROPERTIES LABELS validation)

# Golden outputs: every preset (shortened) through the server's validate/run path, hashed bit for
# bit and compared with tests/golden/presets.sha256 (refactorings keep behaviour unchanged).
add_executable(preset_golden golden/preset_golden.cpp)
target_link_libraries(preset_golden PRIVATE orbitlab_jobs orbitlab_auth)
add_test(NAME golden.presets
  COMMAND preset_golden --check ${CMAKE_CURRENT_SOURCE_DIR}/golden/presets.sha256)
set_tests_properties(golden.presets PROPERTIES LABELS golden TIMEOUT 600)
