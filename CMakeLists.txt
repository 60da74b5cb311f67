cmake_minimum_required(VERSION 3.20)
project(satdem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SATDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SATDEM_NATIVE "Optimise for the build machine (-march=native)" ON)
option(SATDEM_OPENMP "Use OpenMP for the per-step loops" ON)
option(SATDEM_BENCH "Build the benchmarks in bench/" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 QUIET)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
if(SATDEM_OPENMP)
  find_package(OpenMP REQUIRED)
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(SATDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(SATDEM_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-march=native)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# The library: everything under src/ except the command-line front end.
file(GLOB_RECURSE SATDEM_LIB_SOURCES CONFIGURE_DEPENDS src/core/*.cpp src/model/*.cpp
     src/state/*.cpp src/neighbor/*.cpp src/engine/*.cpp src/loading/*.cpp src/sample/*.cpp
     src/io/*.cpp)
add_library(satdem_lib STATIC ${SATDEM_LIB_SOURCES})
target_include_directories(satdem_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(satdem_lib PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt
                      nlohmann_json::nlohmann_json)
target_compile_definitions(satdem_lib PUBLIC SATDEM_VERSION="${PROJECT_VERSION}"
                           SATDEM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
if(SATDEM_OPENMP)
  target_link_libraries(satdem_lib PUBLIC OpenMP::OpenMP_CXX)
endif()

file(GLOB_RECURSE SATDEM_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(satdem ${SATDEM_CLI_SOURCES})
target_link_libraries(satdem PRIVATE satdem_lib)
if(CLI11_FOUND)
  target_link_libraries(satdem PRIVATE CLI11::CLI11)
endif()

enable_testing()
include(GoogleTest)
file(GLOB_RECURSE SATDEM_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
add_executable(satdem_tests ${SATDEM_TEST_SOURCES})
target_link_libraries(satdem_tests PRIVATE satdem_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(satdem_tests PRIVATE SATDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests"
                           SATDEM_BINARY="$<TARGET_FILE:satdem>")
add_dependencies(satdem_tests satdem)
gtest_discover_tests(satdem_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(SATDEM_BENCH AND NOT SATDEM_SANITIZE)
  file(GLOB SATDEM_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  if(SATDEM_BENCH_SOURCES)
    add_executable(satdem_bench ${SATDEM_BENCH_SOURCES})
    target_link_libraries(satdem_bench PRIVATE satdem_lib)
  endif()
endif()
