cmake_minimum_required(VERSION 3.25)
project(snowpile VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(SNOWPILE_BUILD_TESTS "Build tests" ON)
option(SNOWPILE_NATIVE "Tune for this CPU (-march=native)" OFF)

# The core version is part of a job's identity (DESIGN.md, "The service").
set(SNOWPILE_CORE_VERSION "${PROJECT_VERSION}")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Protobuf REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GRPCPP REQUIRED IMPORTED_TARGET grpc++)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
if(SNOWPILE_NATIVE)
  add_compile_options(-march=native)
endif()

enable_testing()

add_subdirectory(proto)
add_subdirectory(server/dem)
add_subdirectory(server/store)
add_subdirectory(server/jobs)
add_subdirectory(server/rpc)
add_subdirectory(server/app)
add_subdirectory(client)
if(SNOWPILE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
