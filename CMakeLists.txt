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
option(SATDEM_FUZZ "Build the libFuzzer targets of fuzz/ (clang, with SATDEM_SANITIZE)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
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
  if(SATDEM_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      message(FATAL_ERROR "SATDEM_FUZZ needs clang++ (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
    endif()
    # coverage for libFuzzer in every object, so the sanitizer build's libraries serve the fuzzers;
    # the sanitizers keep clang from vectorising the `omp simd` loops, which it would report
    add_compile_options(-fsanitize=fuzzer-no-link -Wno-pass-failed)
  endif()
elseif(SATDEM_FUZZ)
  message(FATAL_ERROR "SATDEM_FUZZ needs SATDEM_SANITIZE=ON")
elseif(SATDEM_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-march=native)
endif()
# -fno-math-errno: the code never reads errno, and it lets the compiler treat tan, log, sqrt as
# pure functions. (Link-time optimisation was measured: no gain on the saturated law's loop.)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG -fno-math-errno")

# Layered libraries: each layer sees only the ones below it (core <- model <- engine; core <-
# neighbor/sample <- engine <- cli), so the physics cannot grow a dependency on the engine.
function(satdem_layer name)
  cmake_parse_arguments(L "" "" "DIRS;DEPS" ${ARGN})
  set(globs)
  foreach(d ${L_DIRS})
    list(APPEND globs src/${d}/*.cpp)
  endforeach()
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${globs})
  if(NOT srcs)  # a layer still being written
    set(srcs ${CMAKE_CURRENT_BINARY_DIR}/empty_${name}.cpp)
    file(WRITE ${srcs} "")
  endif()
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${L_DEPS})
endfunction()

satdem_layer(satdem_core DIRS core io DEPS Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt
             nlohmann_json::nlohmann_json)
target_compile_definitions(satdem_core PUBLIC SATDEM_VERSION="${PROJECT_VERSION}"
                           SATDEM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
if(SATDEM_OPENMP)
  target_link_libraries(satdem_core PUBLIC OpenMP::OpenMP_CXX)
else()
  # the force loop's `omp simd` loops still vectorise without the OpenMP runtime
  target_compile_options(satdem_core PUBLIC -fopenmp-simd)
endif()
satdem_layer(satdem_model DIRS model DEPS satdem_core)
satdem_layer(satdem_sample DIRS neighbor sample DEPS satdem_core)
add_custom_command(TARGET satdem_sample POST_BUILD
                   COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/sample-cache)
satdem_layer(satdem_engine DIRS state engine loading run scenario DEPS satdem_model satdem_sample)

file(GLOB_RECURSE SATDEM_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(satdem ${SATDEM_CLI_SOURCES})
target_link_libraries(satdem PRIVATE satdem_engine CLI11::CLI11)

# One test executable per layer, so a layer's tests build without the layers above it.
enable_testing()
include(GoogleTest)
function(satdem_tests name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS tests/${dir}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SATDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests"
                             SATDEM_BINARY="$<TARGET_FILE:satdem>")
  add_dependencies(${name} satdem)
  # The tests that run scenarios on the default sample generate it once (SATDEM_SAMPLE_CACHE,
  # docs/SAMPLE_FORMAT.md); the cache is emptied whenever the generator's layer is rebuilt. One
  # OpenMP thread per test: ctest -j2 runs two at once on two cores, and two-thread runs beside
  # each other would wait at every barrier for a thread the other test holds off the core (the
  # tests of thread counts set theirs explicitly, -j or omp_set_num_threads).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                       ENVIRONMENT "SATDEM_SAMPLE_CACHE=${CMAKE_CURRENT_BINARY_DIR}/sample-cache;OMP_NUM_THREADS=1")
endfunction()
satdem_tests(satdem_core_tests core satdem_core)
satdem_tests(satdem_model_tests model satdem_model)
satdem_tests(satdem_sample_tests sample satdem_sample)
satdem_tests(satdem_engine_tests engine satdem_engine)
satdem_tests(satdem_scenario_tests scenario satdem_engine)
satdem_tests(satdem_checkpoint_tests checkpoint satdem_engine)
satdem_tests(satdem_run_tests run satdem_engine)

# The libFuzzer targets (fuzz/run.sh runs them; SATDEM_FUZZ_BINARIES=build-asan/fuzz uses these).
if(SATDEM_FUZZ)
  foreach(target scenario sample checkpoint)
    add_executable(${target}_fuzzer fuzz/${target}_fuzzer.cpp)
    target_link_libraries(${target}_fuzzer PRIVATE satdem_engine)
    target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
    set_target_properties(${target}_fuzzer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endforeach()
endif()

# The Python module (python/, docs/PYTHON.md).
option(SATDEM_PYTHON_MODULE "Build the Python module satdem (pybind11)" ON)
if(SATDEM_PYTHON_MODULE)
  add_subdirectory(python)
endif()

if(SATDEM_BENCH AND NOT SATDEM_SANITIZE)
  file(GLOB SATDEM_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  if(SATDEM_BENCH_SOURCES)
    add_executable(satdem_bench ${SATDEM_BENCH_SOURCES})
    target_link_libraries(satdem_bench PRIVATE satdem_engine)
  endif()
endif()
