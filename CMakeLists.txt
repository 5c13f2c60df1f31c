cmake_minimum_required(VERSION 3.25)
project(orbitlab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# /usr/bin/python3 carries Debian's python3-grpcio/grpc-tools; the python3 first on PATH does not.
set(ORBITLAB_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with grpc_tools and grpcio")

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Odeint (engine), Beast/Asio (HTTP front)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # gzip of HTTP answers
find_package(OpenSSL REQUIRED)  # SHA-256 of access tokens; TLS of both listeners
find_package(PkgConfig REQUIRED)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET libpqxx)  # the PostgreSQL job store (Debian libpqxx-dev 6.4)

add_compile_options(-Wall -Wextra -Wpedantic)

option(ORBITLAB_FUZZ "Build only the libFuzzer targets (tests/fuzz; needs clang)" OFF)

add_subdirectory(proto)
add_subdirectory(engine)
add_subdirectory(server)
if(ORBITLAB_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(web)
add_subdirectory(clients)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
