#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite: the Release build, then the same tests under
# AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/).
#   scripts/test.sh               # everything
#   SATDEM_NO_ASAN=1 scripts/test.sh   # Release tests only
set -euo pipefail
cd "$(dirname "$0")/.."
# each stage prints its elapsed time, so a CI log shows where the time goes
START=$SECONDS
stage() { echo "== [$((SECONDS - START)) s] $*"; }
scripts/setup.sh

stage "source format (scripts/format.sh --check)"
scripts/format.sh --check

stage "Release tests"
(cd build && ctest --output-on-failure -j2)

stage "quick campaign (satdem reproduce --quick)"
build/satdem reproduce --quick --out build/reproduce-quick --force
test -s build/reproduce-quick/report.md
grep -q '"targets"' build/reproduce-quick/summary.json

if [ "${SATDEM_NO_ASAN:-0}" != "1" ]; then
  stage "AddressSanitizer + UndefinedBehaviorSanitizer build and tests (clang++)"
  # clang: a second compiler's warnings, and the same build gives the libFuzzer targets below
  # (SATDEM_FUZZ), so the sources are compiled once for both
  # -O1 -gline-tables-only: the sanitizers' usual level, with file:line in their reports; a fifth
  # less compile time than -O2 -g (measured on src/scenario/run.cpp, the largest source).
  # A unity build (CMAKE_UNITY_BUILD: the sources of each target compiled 8 at a time): this
  # build is made once and thrown away, and it compiles in about 12 CPU-minutes against about 24
  # (8 minutes of wall time on 2 cores, 2026-12-17); it also keeps the sources free of clashing
  # file-local names. The Release build stays one object per source, for incremental rebuilds.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DSATDEM_SANITIZE=ON -DSATDEM_FUZZ=ON -DSATDEM_BENCH=OFF \
        -DCMAKE_UNITY_BUILD=ON > build-asan.log 2>&1 ||
    { cat build-asan.log; exit 1; }
  ninja -C build-asan -j"$(nproc)" >> build-asan.log 2>&1 || { tail -50 build-asan.log; exit 1; }
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  # The long end-to-end runs (lab tests on a sample, Love-Weber, the generator's checks of the
  # default sample, the byte comparisons of whole runs across thread counts and signals) run in
  # the Release suite only: under the sanitizers they would take most of CI's time (the default
  # sample's generation alone is about 3 minutes there), and the code they drive is exercised
  # under the sanitizers by the tests on small samples (engine, checkpoints, resume, guards).
  # So do the guards' quiet runs of three shipped scenarios on the default sample (190 s under the
  # sanitizers, against 183 s for the other 125 tests together, ctest -j2) and the 1e5 steps of
  # the energy test (143 s there; the same loops run here in the shorter tests), and the
  # comparison of `mpirun satdem ...` on 1 to 4 ranks (some twenty runs, campaigns and studies
  # included, about 2 minutes here; the decomposed engine and run layer run under the sanitizers
  # in Mpi.Ranks*, whose DecomposedRun.* tests step a Run over the ranks).
  # The packing by cells and the sample file over the ranks run here in Mpi.Ranks2, on 2 ranks;
  # their one-rank copies in satdem_parallel_tests (the same code with no messages, 158 s of
  # the 450 s here, 2026-12-21) do not, but for the two that Mpi.Ranks2 leaves out
  # (PackingByCells.MeetsTheSpecification, PackingByCells.CylinderKeptAndNumberedAgainAlike),
  # which also check the packing's code for leaks (Mpi.Ranks2 runs without the leak check).
  (cd build-asan && ctest --output-on-failure -j2 \
     -E '^(LabTests|LoveWeber|Generator)\.|^Determinism\.RunOutputs|^Energy\.ConservedWithoutDampingOver1e5Steps$|^Interrupt\.|^Guards\.QuietOnNormalRuns$|^MpiRun\.|^PackingByCells\.(SameSpheresOnAnyNumberOfRanks|StatisticsAreThoseOfTheWholeSample|FileWrittenBySlicesIsSaveSamples)$|^SampleFileOverRanks\.SlicesAreTheFileAndDefectsTheSameMessages$')
fi
# libFuzzer targets (fuzz/run.sh): SATDEM_FUZZ_SECONDS per target, 20 by default in CI (CI=true),
# 0 (skipped) by default elsewhere. Each CI run adds its own 20 s of fresh inputs per target to
# the seed corpus and the regressions, which every build replays (FuzzRegressions.*).
FUZZ_SECONDS=${SATDEM_FUZZ_SECONDS:-$([ "${CI:-}" = "true" ] && echo 20 || echo 0)}
if [ "$FUZZ_SECONDS" -gt 0 ]; then
  stage "fuzzing: $FUZZ_SECONDS s per target (fuzz/run.sh)"
  if [ "${SATDEM_NO_ASAN:-0}" != "1" ]; then
    SATDEM_FUZZ_BINARIES=build-asan/fuzz fuzz/run.sh "$FUZZ_SECONDS"
  else
    fuzz/run.sh "$FUZZ_SECONDS"
  fi
else
  echo "== fuzzing skipped (SATDEM_FUZZ_SECONDS=60 scripts/test.sh runs it)"
fi
stage "all tests passed"
