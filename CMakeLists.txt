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
# AVX2 without fused multiply-adds: the same IEEE operations in the same order,
# so the same results to the bit as the baseline x86-64 build, in 9.6% fewer
# instructions (three-operand forms spare the register copies of SSE2;
# docs/performance.md, fifteenth round). -mno-fma also keeps gcc from fusing
# and Eigen from its multiply-add intrinsics (EIGEN_VECTORIZE_FMA), which
# -march=native turns on. On by default where the configuring CPU has AVX2, as
# a build is made where it runs (deploy/setup.sh); SNOWPILE_NATIVE overrides it.
include(CheckCXXSourceRuns)
check_cxx_source_runs("int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"avx2\") ? 0 : 1; }"
                      SNOWPILE_CPU_HAS_AVX2)
option(SNOWPILE_AVX2 "AVX2 without FMA: the baseline build's results, faster" ${SNOWPILE_CPU_HAS_AVX2})
option(SNOWPILE_FUZZ "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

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
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_compile_options(-Wall -Wextra -Wpedantic)
if(SNOWPILE_NATIVE)
  add_compile_options(-march=native)
elseif(SNOWPILE_AVX2)
  add_compile_options(-mavx2 -mno-fma)
  add_library(snowpile_avx2_guard OBJECT cmake/avx2_guard.cpp)
  target_compile_options(snowpile_avx2_guard PRIVATE -mno-avx)
  link_libraries(snowpile_avx2_guard)  # every target below
endif()

enable_testing()

add_subdirectory(proto)
add_subdirectory(server/auth)
add_subdirectory(server/dem)
add_subdirectory(server/store)
add_subdirectory(server/jobs)
add_subdirectory(server/rpc)
add_subdirectory(server/app)
add_subdirectory(client)
add_subdirectory(web)
if(SNOWPILE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SNOWPILE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
