# BasinTwin: a numerical twin of a wave-basin campaign on a moored floating wind foundation.
cmake_minimum_required(VERSION 3.25)
project(BasinTwin VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Focused-wave harmonic separation campaigns as a service")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BASINTWIN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BASINTWIN_BUILD_TESTS "Build the test suite" ON)
option(BASINTWIN_BUILD_BENCH "Build the benchmarks in bench/" ON)
# BASINTWIN_WERROR=ON ./scripts/dev build (or -DBASINTWIN_WERROR=ON): a warning fails the build.
option(BASINTWIN_WERROR "Treat compiler warnings of the project's own targets as errors" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(BasinTwinHelpers)

# Every dependency comes from a Debian 12 package (scripts/dev installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
# xxHash (Debian libxxhash-dev): the store's fast verification hash of channel data.
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL 3 REQUIRED)

if(BASINTWIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests/testing)
endif()

add_subdirectory(proto)
add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(client-cli)
add_subdirectory(clients/python)
# web-dashboard/ is built by npm (scripts/dev); its tests register in tests/browser/.

if(BASINTWIN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)
if(BASINTWIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
