#!/usr/bin/env bash
# Builds the libFuzzer targets (clang++, -fsanitize=fuzzer,address,undefined; CMake option
# SATDEM_FUZZ) and runs each for SECONDS (default 60, or $SATDEM_FUZZ_SECONDS); exits non-zero on any crash,
# sanitizer report, leak or hang, leaving the input in build-fuzz/artifacts/.
#   fuzz/run.sh            # 60 s per target
#   fuzz/run.sh 10         # 10 s per target
#   fuzz/run.sh 30 sample  # one target
#   SATDEM_FUZZ_BINARIES=build-asan/fuzz fuzz/run.sh 30   # the targets of a CMake build made with
#       CXX=clang++ -DSATDEM_SANITIZE=ON -DSATDEM_FUZZ=ON (what scripts/test.sh does), not built here
# A crash found becomes a regression: put its input in fuzz/regressions/<target>/ (the test
# FuzzRegressions.EachInputIsHandled replays them in every build).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-${SATDEM_FUZZ_SECONDS:-60}}
TARGETS=${2:-"scenario sample checkpoint slice"}
BUILD=${SATDEM_FUZZ_BUILD:-build-fuzz}
CXX=${SATDEM_FUZZ_CXX:-clang++}
JOBS=${SATDEM_FUZZ_JOBS:-2}
command -v "$CXX" > /dev/null || { echo "fuzz/run.sh: $CXX not found (apt-get install clang libclang-rt-14-dev)"; exit 1; }
mkdir -p "$BUILD/artifacts"
BINARIES=${SATDEM_FUZZ_BINARIES:-}
if [ -n "$BINARIES" ]; then
  for t in $TARGETS; do
    [ -x "$BINARIES/${t}_fuzzer" ] || { echo "fuzz/run.sh: $BINARIES/${t}_fuzzer not found (SATDEM_FUZZ_BINARIES)"; exit 1; }
  done
else
  # the fuzz targets of a sanitizer build with clang (CMake option SATDEM_FUZZ): only the
  # libraries they link are built, with every source CMake knows (no list to keep here)
  echo "== fuzz: building with $CXX in $BUILD"
  CXX="$CXX" cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSATDEM_SANITIZE=ON \
        -DSATDEM_FUZZ=ON -DSATDEM_BENCH=OFF > "$BUILD/cmake.log" 2>&1 || { cat "$BUILD/cmake.log"; exit 1; }
  # shellcheck disable=SC2046
  ninja -C "$BUILD" -j"$JOBS" $(for t in $TARGETS; do echo "${t}_fuzzer"; done) > "$BUILD/ninja.log" 2>&1 ||
    { tail -50 "$BUILD/ninja.log"; exit 1; }
  BINARIES=$BUILD/fuzz
fi

[ "$SECONDS_EACH" -gt 0 ] || { echo "== fuzz: built, not run (0 s)"; exit 0; }
status=0
for t in $TARGETS; do
  echo "== fuzz: $t for $SECONDS_EACH s"
  mkdir -p "$BUILD/corpus/$t"
  # the first folder receives new inputs; the seed corpus and the regressions are only read
  # (git keeps no empty folder: a target without regressions has none in a fresh clone)
  dirs=("$BUILD/corpus/$t")
  for d in "fuzz/corpus/$t" "fuzz/regressions/$t"; do [ -d "$d" ] && dirs+=("$d"); done
  if ! "$BINARIES/${t}_fuzzer" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
        -print_final_stats=1 -artifact_prefix="$BUILD/artifacts/$t-" \
        "${dirs[@]}" > "$BUILD/$t.log" 2>&1; then
    echo "fuzz: $t FAILED; input in $BUILD/artifacts/, log in $BUILD/$t.log:"
    tail -40 "$BUILD/$t.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$BUILD/$t.log" | tr '\n' ' '
    echo
  fi
done
exit $status
