#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite: the Release build, then the same tests under
# AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/).
#   scripts/test.sh               # everything
#   SATDEM_NO_ASAN=1 scripts/test.sh   # Release tests only
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

echo "== Release tests"
(cd build && ctest --output-on-failure -j2)

echo "== quick campaign (satdem reproduce --quick)"
build/satdem reproduce --quick --out build/reproduce-quick --force
test -s build/reproduce-quick/report.md
grep -q '"targets"' build/reproduce-quick/summary.json

if [ "${SATDEM_NO_ASAN:-0}" != "1" ]; then
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer tests"
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSATDEM_SANITIZE=ON \
        -DSATDEM_BENCH=OFF > build-asan.log 2>&1 || { cat build-asan.log; exit 1; }
  ninja -C build-asan -j"$(nproc)" >> build-asan.log 2>&1 || { tail -50 build-asan.log; exit 1; }
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  # The long end-to-end runs (lab tests on a sample, Love-Weber on the default sample) run in the
  # Release suite only: under the sanitizers they would take most of CI's time, and the code they
  # drive is exercised under the sanitizers by the engine tests on small samples.
  (cd build-asan && ctest --output-on-failure -j2 -E '^(LabTests|LoveWeber)\.')
fi
# libFuzzer targets (fuzz/run.sh): SATDEM_FUZZ_SECONDS per target, 60 by default in CI (CI=true),
# 0 (skipped) by default elsewhere.
FUZZ_SECONDS=${SATDEM_FUZZ_SECONDS:-$([ "${CI:-}" = "true" ] && echo 60 || echo 0)}
if [ "$FUZZ_SECONDS" -gt 0 ]; then
  echo "== fuzzing: $FUZZ_SECONDS s per target (fuzz/run.sh)"
  fuzz/run.sh "$FUZZ_SECONDS"
else
  echo "== fuzzing skipped (SATDEM_FUZZ_SECONDS=60 scripts/test.sh runs it)"
fi
echo "== all tests passed"
