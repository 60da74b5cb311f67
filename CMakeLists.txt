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
option(SATDEM_NATIVE "Optimise for the build machine (-march=native); OFF: portable x86-64 (packages, clusters with mixed nodes; cost in bench/RESULTS.md)" ON)
option(SATDEM_OPENMP "Use OpenMP for the per-step loops" ON)
# MPI (docs/PARALLEL.md): the reduction layer and the partition of src/parallel over MPI ranks.
# AUTO: with MPI where a C++ MPI is installed (scripts/setup.sh installs OpenMPI), else without.
set(SATDEM_MPI AUTO CACHE STRING "Build with MPI: ON, OFF or AUTO (ON where found)")
option(SATDEM_TESTS "Build the test suites (GoogleTest) and register them with ctest" ON)
option(SATDEM_BENCH "Build the benchmarks in bench/" ON)
option(SATDEM_FUZZ "Build the libFuzzer targets of fuzz/ (clang, with SATDEM_SANITIZE)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
if(SATDEM_TESTS)
  find_package(GTest REQUIRED)
endif()
if(SATDEM_MPI STREQUAL "AUTO")
  find_package(MPI COMPONENTS CXX QUIET)
  set(SATDEM_WITH_MPI ${MPI_CXX_FOUND})
elseif(SATDEM_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(SATDEM_WITH_MPI ON)
else()
  set(SATDEM_WITH_MPI OFF)
endif()
message(STATUS "satdem: MPI ${SATDEM_WITH_MPI}")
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
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND NOT CMAKE_CXX_FLAGS MATCHES "-march=")
  # portable: the baseline x86-64 instruction set (SSE2), whatever the compiler's own default;
  # a -march= of the user's (CMAKE_CXX_FLAGS, e.g. x86-64-v3 for a known family of nodes) is kept
  add_compile_options(-march=x86-64 -mtune=generic)
endif()
# -fno-math-errno: the code never reads errno, and it lets the compiler treat tan, log, sqrt as
# pure functions. (Link-time optimisation was measured: no gain on the saturated law's loop.)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG -fno-math-errno")

# Precompiled headers (SATDEM_PCH): the third-party and standard headers most sources include are
# parsed once per kind of target instead of once per source. Each layer, test program and the
# command re-parsed them per file: CLI11 alone is about 5 s of each command source, the standard
# library, fmt, Eigen and nlohmann/json 2-4 s of nearly every source (measured with
# -fsyntax-only). One header set for the layers (built in satdem_core, reused by the others: their
# flags are the same), one for the test programs (with GoogleTest) and one for the command (with
# CLI11). Every source still includes what it uses (a build with -DSATDEM_PCH=OFF checks that).
option(SATDEM_PCH "Precompile the common headers (faster builds; OFF checks each source's own includes)" ON)
set(SATDEM_PCH_HEADERS <algorithm> <array> <cmath> <cstdint> <filesystem> <fstream> <limits> <sstream>
    <stdexcept> <string> <string_view> <vector> <Eigen/Core> <Eigen/Geometry> <fmt/format.h>
    <nlohmann/json.hpp>)
function(satdem_pch target)
  if(SATDEM_PCH)
    target_precompile_headers(${target} PRIVATE ${SATDEM_PCH_HEADERS} ${ARGN})
  endif()
endfunction()
function(satdem_pch_reuse target from)
  if(SATDEM_PCH)
    target_precompile_headers(${target} REUSE_FROM ${from})
  endif()
endfunction()

# Layered libraries: one static library per folder of src/, each linking only the layers below it
# (core <- io, model, neighbor <- sample, state <- engine <- loading <- scenario <- cli), so the
# physics cannot grow a dependency on the engine. Position-independent, so that they can be linked
# into a shared object (a Python module, a user's plugin). Each has the alias satdem::<layer>, the
# name an installed satdem exports (find_package(satdem), docs/ARCHITECTURE.md, "Build").
# One explicit source list per layer: a new file is one line here.
include(GNUInstallDirs)
function(satdem_layer layer)
  cmake_parse_arguments(L "" "" "SOURCES;DEPS" ${ARGN})
  add_library(satdem_${layer} STATIC ${L_SOURCES})
  add_library(satdem::${layer} ALIAS satdem_${layer})
  set_target_properties(satdem_${layer} PROPERTIES EXPORT_NAME ${layer} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(satdem_${layer} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/satdem>)
  target_link_libraries(satdem_${layer} PUBLIC ${L_DEPS})
  install(TARGETS satdem_${layer} EXPORT satdemTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY src/${layer}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/satdem/${layer} FILES_MATCHING PATTERN "*.hpp")
  if(layer STREQUAL "core")
    satdem_pch(satdem_core)
  else()
    satdem_pch_reuse(satdem_${layer} satdem_core)
  endif()
endfunction()

satdem_layer(core SOURCES src/core/param_spec.cpp
             DEPS Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(satdem_core PUBLIC SATDEM_VERSION="${PROJECT_VERSION}")
if(SATDEM_OPENMP)
  target_link_libraries(satdem_core PUBLIC OpenMP::OpenMP_CXX)
else()
  # the force loop's `omp simd` loops still vectorise without the OpenMP runtime
  target_compile_options(satdem_core PUBLIC -fopenmp-simd)
endif()
satdem_layer(io SOURCES src/io/atomic_file.cpp src/io/checkpoint.cpp src/io/vtk.cpp
             DEPS satdem_core)
satdem_layer(model SOURCES src/model/link_driver.cpp src/model/link_params.cpp src/model/projectile.cpp
             src/model/saturated_law.cpp DEPS satdem_core)
satdem_layer(neighbor SOURCES src/neighbor/pair_search.cpp DEPS satdem_core)
satdem_layer(parallel SOURCES src/parallel/comm.cpp src/parallel/halo.cpp src/parallel/partition.cpp
             src/parallel/partition_over_ranks.cpp DEPS satdem_core)
if(SATDEM_WITH_MPI)
  target_link_libraries(satdem_parallel PUBLIC MPI::MPI_CXX)
  # OMPI_SKIP_MPICXX, MPICH_SKIP_MPICXX: the C API only (the deprecated C++ bindings warn)
  target_compile_definitions(satdem_parallel PRIVATE SATDEM_HAVE_MPI OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
endif()
satdem_layer(sample SOURCES src/sample/generator.cpp src/sample/interaction_radius.cpp
             src/sample/measure_over_ranks.cpp src/sample/packing_over_ranks.cpp src/sample/sample_cache.cpp
             src/sample/sample_file.cpp src/sample/saturation_field.cpp src/sample/statistics.cpp
             DEPS satdem_io satdem_neighbor satdem_parallel)
add_custom_command(TARGET satdem_sample POST_BUILD
                   COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/sample-cache)
satdem_layer(state SOURCES src/state/interactions.cpp DEPS satdem_model)
satdem_layer(engine SOURCES src/engine/law_table.cpp src/engine/simulation.cpp src/engine/stability.cpp DEPS satdem_state satdem_neighbor satdem_parallel)
# The force loop (law_table.cpp) in 512-bit vectors where the build machine has them: GCC
# prefers 256 bits on AVX-512 machines (for the clock penalty of older Xeons), and on this loop
# the wide form is 8 % faster (a uniaxial compression on the default sample, the same history
# bit for bit; bench/RESULTS.md). Without AVX-512 the option changes nothing. Its own flags keep
# it off the shared precompiled header.
if(SATDEM_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set_source_files_properties(src/engine/law_table.cpp PROPERTIES
                              COMPILE_OPTIONS "-mprefer-vector-width=512" SKIP_PRECOMPILE_HEADERS ON)
endif()
# one rank's part of a decomposed run: its spheres and their ghosts, the halo exchange
satdem_layer(domain SOURCES src/domain/local_domain.cpp DEPS satdem_engine satdem_parallel)
satdem_layer(loading SOURCES src/loading/lab_test.cpp src/loading/test_types/hydrostatic.cpp src/loading/test_types/impact.cpp
             src/loading/test_types/oedometric.cpp src/loading/test_types/relax.cpp src/loading/test_types/sample.cpp
             src/loading/test_types/triaxial.cpp DEPS satdem_engine)
satdem_layer(scenario SOURCES src/scenario/scenario.cpp DEPS satdem_loading satdem_sample satdem_io)
satdem_layer(run SOURCES src/run/checkpoint_policy.cpp src/run/diagnostics.cpp src/run/guards.cpp
             src/run/history.cpp src/run/memory_check.cpp src/run/recorders.cpp src/run/run.cpp src/run/run_scenario.cpp
             src/run/state_codec.cpp src/run/state_slices.cpp src/run/summary.cpp src/run/thread_placement.cpp
             DEPS satdem_scenario satdem_domain)
satdem_layer(campaign SOURCES src/campaign/calibrate.cpp src/campaign/campaign.cpp src/campaign/child_process.cpp
             src/campaign/impact_study.cpp src/campaign/penetration.cpp src/campaign/rate_check.cpp
             DEPS satdem_run)

# The command. It alone knows where its data are (src/cli/data_dir.cpp): SATDEM_DATA_DIR, else
# <prefix>/share/satdem beside an installed binary, else this source tree for a build-tree binary.
add_executable(satdem src/cli/calibrate_command.cpp src/cli/data_dir.cpp src/cli/impact_study_command.cpp
               src/cli/link_command.cpp src/cli/main.cpp
               src/cli/python_script.cpp src/cli/reproduce_command.cpp src/cli/resume_command.cpp
               src/cli/run_command.cpp src/cli/sample_command.cpp)
target_link_libraries(satdem PRIVATE satdem_campaign satdem_parallel CLI11::CLI11)
target_compile_definitions(satdem PRIVATE SATDEM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
satdem_pch(satdem <CLI/CLI.hpp>)

# Installation: the program, its data under share/satdem (what `satdem reproduce` and
# `satdem calibrate` read: parameter files, targets, shipped scenarios, the plot scripts), and the
# libraries with their headers and a CMake package (lib/cmake/satdem: find_package(satdem)).
install(TARGETS satdem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY params validation scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/satdem)
install(FILES scripts/plot_campaign.py scripts/plot_impact.py scripts/plot_impact_study.py scripts/plot_link.py
        scripts/plot_sample.py scripts/satdem_vtp.py scripts/campaign_data.py scripts/compare_campaigns.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/satdem/scripts)
include(CMakePackageConfigHelpers)
install(EXPORT satdemTargets NAMESPACE satdem:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/satdem)
configure_package_config_file(cmake/satdemConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/satdemConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/satdem)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/satdemConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/satdemConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/satdemConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/satdem)

if(SATDEM_TESTS)
# One test executable per layer, so a layer's tests build without the layers above it.
enable_testing()
include(GoogleTest)
function(satdem_tests name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SATDEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests"
                             SATDEM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}" SATDEM_BINARY="$<TARGET_FILE:satdem>")
  add_dependencies(${name} satdem)
  if(name STREQUAL "satdem_core_tests")
    satdem_pch(${name} <gtest/gtest.h>)
  else()
    satdem_pch_reuse(${name} satdem_core_tests)
  endif()
  # The tests that run scenarios on the default sample generate it once (SATDEM_SAMPLE_CACHE,
  # docs/SAMPLE_FORMAT.md); the cache is emptied whenever the generator's layer is rebuilt. One
  # OpenMP thread per test: ctest -j2 runs two at once on two cores, and two-thread runs beside
  # each other would wait at every barrier for a thread the other test holds off the core (the
  # tests of thread counts set theirs explicitly, -j or omp_set_num_threads).
  # (Two variables cannot go in one ENVIRONMENT here: gtest_discover_tests splits the list, and
  # the second became a property name, so OMP_NUM_THREADS=1 was never set and a test beside
  # another ran on two threads that waited at every barrier: the calibration test took 479 s
  # instead of 12 s. Hence one variable per property.)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                       ENVIRONMENT "SATDEM_SAMPLE_CACHE=${CMAKE_CURRENT_BINARY_DIR}/sample-cache"
                       ENVIRONMENT_MODIFICATION "OMP_NUM_THREADS=set:1")
endfunction()
satdem_tests(satdem_core_tests SOURCES tests/core/test_exact_sum.cpp tests/core/test_lanczos.cpp tests/core/test_log1p_small.cpp DEPS satdem_core)
satdem_tests(satdem_parallel_tests SOURCES tests/parallel/test_partition.cpp tests/parallel/test_comm.cpp
             tests/parallel/test_halo.cpp tests/parallel/test_decomposed.cpp
             tests/parallel/test_partition_over_ranks.cpp tests/parallel/test_packing_over_ranks.cpp
             DEPS satdem_domain satdem_sample)
if(SATDEM_WITH_MPI)
  # The reduction layer on 1, 2 and 4 ranks (oversubscribed on a 2-core machine): the same bits
  # on any number of ranks. Its own main (MPI started before the tests, ended after them).
  add_executable(satdem_mpi_tests tests/parallel/mpi_main.cpp tests/parallel/test_comm.cpp
                 tests/parallel/test_decomposed_mpi.cpp tests/parallel/test_run_mpi.cpp
                 tests/parallel/test_partition_over_ranks.cpp tests/parallel/test_packing_over_ranks.cpp
                 tests/parallel/test_setup_by_region_mpi.cpp)
  target_link_libraries(satdem_mpi_tests PRIVATE satdem_run satdem_domain satdem_loading satdem_sample
                        GTest::gtest)
  target_compile_definitions(satdem_mpi_tests PRIVATE SATDEM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # OpenMPI refuses to start as root unless told (CI containers run as root). Under the
  # sanitizers the leak check is off for these runs only: OpenMPI keeps what MPI_Init allocates
  # (in plug-ins it unloads, so no suppression can name them); AddressSanitizer and UBSan still
  # watch every access, and the one-rank suite (satdem_parallel_tests) checks this code for leaks.
  # In containers the shared-memory transport's single-copy mode (CMA) is often not permitted:
  # the plain copy is used instead (the tests' messages are small either way).
  # OMP_WAIT_POLICY=passive: these runs put more ranks x threads than cores on the machine (2
  # ranks x 2 threads, or 4 ranks, on CI's two cores), and OpenMP's default spinning at its
  # barriers then takes the cores from the rank that has work: the triaxial run of
  # tests/scenario/mpi_run.sh on 2 ranks x 2 threads took 55.7 s against 2.8 s passive (medians
  # of 3), Mpi.Ranks4 182 s against 20 s, MpiRun 400 s against 107 s (2026-12-21; bench/RESULTS.md).
  # The results do not depend on it; `satdem run` warns of such a placement (run/thread_placement.hpp).
  set(SATDEM_MPI_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive;OMPI_MCA_btl_vader_single_copy_mechanism=none")
  if(SATDEM_SANITIZE)
    list(APPEND SATDEM_MPI_TEST_ENV "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
  # Under the sanitizers the packing's two longest checks (a 3,300-sphere box twice, and three
  # packings with the cylinder) run in satdem_parallel_tests, on one rank, alone: on 2 and 4
  # oversubscribed ranks they take the run past its time (each packing some 70 s under ASan).
  set(SATDEM_MPI_TEST_ARGS "")
  if(SATDEM_SANITIZE)
    set(SATDEM_MPI_TEST_ARGS
        "--gtest_filter=-PackingByCells.MeetsTheSpecification:PackingByCells.CylinderKeptAndNumberedAgainAlike")
  endif()
  # Under the sanitizers on 2 ranks only: 4 oversubscribed ranks there took 223-340 s alone and
  # ran past their 600 s beside the other tests on CI's two cores (2026-12-21), and they run the
  # code of 2 ranks with more cuts; one rank (207-252 s there) runs the code of 2 without its
  # messages. The Release suite runs all three.
  set(SATDEM_MPI_RANKS 1 2 4)
  if(SATDEM_SANITIZE)
    set(SATDEM_MPI_RANKS 2)
  endif()
  foreach(np ${SATDEM_MPI_RANKS})
    add_test(NAME Mpi.Ranks${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe
                     $<TARGET_FILE:satdem_mpi_tests> ${SATDEM_MPI_TEST_ARGS})
    set_tests_properties(Mpi.Ranks${np} PROPERTIES TIMEOUT 600 ENVIRONMENT "${SATDEM_MPI_TEST_ENV}")
    # COST: in the Release suite the longest tests start first on a fresh clone (which has no
    # timings for ctest to order by), beside the short ones, rather than last (MpiRun 370 s and
    # Mpi.Ranks4 216 s: the suite took 406 s against 433 s, 2026-12-21; with the passive wait
    # policy above, MpiRun 170 s and Mpi.Ranks4 74 s beside the rest, the suite 173 s). Not under the sanitizers:
    # there Mpi.Ranks2 beside the packing tests took 317 s against 166 s alone at the end, and the
    # suite 601 s against 479 s (its waiting ranks spin; with OMPI_MCA_mpi_yield_when_idle=1
    # Mpi.Ranks2 took 411 s).
    if(NOT SATDEM_SANITIZE)
      set_tests_properties(Mpi.Ranks${np} PROPERTIES COST ${np}00)
    endif()
  endforeach()
  # `mpirun -np N satdem run`: the same history.csv and summary.json as one rank, and refusals
  add_test(NAME MpiRun.SameFilesOnAnyRankCountAndRefusals
           COMMAND ${CMAKE_SOURCE_DIR}/tests/scenario/mpi_run.sh $<TARGET_FILE:satdem>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scenarios)
  set_tests_properties(MpiRun.SameFilesOnAnyRankCountAndRefusals PROPERTIES TIMEOUT 600
                       ENVIRONMENT "${SATDEM_MPI_TEST_ENV}" COST 1000)
endif()
satdem_tests(satdem_model_tests SOURCES tests/model/test_link_command.cpp tests/model/test_link_params.cpp
             tests/model/test_link_energy.cpp tests/model/test_pore_pressure.cpp tests/model/test_projectile.cpp tests/model/test_rate_effect.cpp tests/model/test_saturated_law.cpp tests/model/test_saturated_properties.cpp tests/model/test_shear_compaction.cpp DEPS satdem_model)
satdem_tests(satdem_sample_tests SOURCES tests/sample/test_generator.cpp tests/sample/test_pair_search.cpp
             tests/sample/test_sample_cli.cpp tests/sample/test_sample_file.cpp tests/sample/test_saturation_field.cpp tests/sample/test_statistics.cpp
             DEPS satdem_sample)
satdem_tests(satdem_engine_tests SOURCES tests/engine/test_breakage.cpp tests/engine/test_compute_forces.cpp
             tests/engine/test_conservation.cpp tests/engine/test_invariance.cpp
             tests/engine/test_love_weber_interior.cpp tests/engine/test_neighbor_update.cpp tests/engine/test_pair.cpp
             tests/engine/test_pore_pressure_engine.cpp tests/engine/test_shear_compaction_engine.cpp tests/engine/test_projectile_engine.cpp tests/engine/test_saturated_loop.cpp tests/engine/test_servo.cpp tests/engine/test_tables.cpp
             DEPS satdem_loading satdem_sample)
satdem_tests(satdem_scenario_tests SOURCES tests/scenario/test_bad_scenarios.cpp tests/scenario/test_impact.cpp
             tests/scenario/test_impact_study.cpp tests/scenario/test_keys.cpp tests/scenario/test_penetration_laws.cpp
             tests/scenario/test_lab_tests.cpp tests/scenario/test_quasi_static.cpp tests/scenario/test_reproduce.cpp tests/scenario/test_undrained.cpp
             tests/scenario/test_run_outputs.cpp DEPS satdem_campaign)
satdem_tests(satdem_checkpoint_tests SOURCES tests/checkpoint/test_bad_inputs.cpp tests/checkpoint/test_checkpoint.cpp
             tests/checkpoint/test_fuzz_regressions.cpp tests/checkpoint/test_guards.cpp
             tests/checkpoint/test_state_slices.cpp
             DEPS satdem_run)
satdem_tests(satdem_run_tests SOURCES tests/run/test_history_csv.cpp tests/run/test_memory_check.cpp tests/run/test_run.cpp
             tests/run/test_thread_placement.cpp DEPS satdem_run)

# The install, checked from a temporary prefix: the installed binary finds its data under
# <prefix>/share/satdem and runs a shipped scenario's check from another directory; a small C++
# project finds the libraries with find_package(satdem) and links satdem::campaign. Not in the
# sanitizer build: its libraries need the sanitizer runtimes, which the package does not export.
if(NOT SATDEM_SANITIZE)
set(SATDEM_INSTALL_TEST_PREFIX ${CMAKE_CURRENT_BINARY_DIR}/install-test)
add_test(NAME Install.Prefix
         COMMAND ${CMAKE_COMMAND} --install ${CMAKE_CURRENT_BINARY_DIR} --prefix ${SATDEM_INSTALL_TEST_PREFIX})
set_tests_properties(Install.Prefix PROPERTIES FIXTURES_SETUP satdem_install)
add_test(NAME Install.ShippedScenario
         COMMAND ${CMAKE_COMMAND} -DPREFIX=${SATDEM_INSTALL_TEST_PREFIX} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install-test-run
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install/installed_binary.cmake)
add_test(NAME Install.FindPackage
         COMMAND ${CMAKE_COMMAND} -DPREFIX=${SATDEM_INSTALL_TEST_PREFIX} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install-test-consumer
                 -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/tests/install/consumer -DGENERATOR=${CMAKE_GENERATOR}
                 -DCXX=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install/consumer.cmake)
set_tests_properties(Install.ShippedScenario Install.FindPackage PROPERTIES FIXTURES_REQUIRED satdem_install
                     ENVIRONMENT "SATDEM_DATA_DIR=" TIMEOUT 300)
endif()
endif()

# The libFuzzer targets (fuzz/run.sh runs them; SATDEM_FUZZ_BINARIES=build-asan/fuzz uses these).
if(SATDEM_FUZZ)
  foreach(target scenario sample checkpoint slice)
    add_executable(${target}_fuzzer fuzz/${target}_fuzzer.cpp)
    target_link_libraries(${target}_fuzzer PRIVATE satdem_campaign)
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
  add_executable(satdem_bench bench/bench_engine.cpp bench/exact_sum.cpp bench/stream.cpp)
  target_link_libraries(satdem_bench PRIVATE satdem_campaign)
  if(SATDEM_WITH_MPI)
    # the decomposed engine against ranks (docs/PARALLEL.md)
    add_executable(satdem_mpi_bench bench/decomposed.cpp)
    target_link_libraries(satdem_mpi_bench PRIVATE satdem_domain satdem_sample)
  endif()
endif()
