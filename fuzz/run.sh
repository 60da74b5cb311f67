#!/usr/bin/env bash
# Builds the libFuzzer targets (clang++, -fsanitize=fuzzer,address,undefined) against the sources
# and runs each for SECONDS (default 60, or $SATDEM_FUZZ_SECONDS); exits non-zero on any crash,
# sanitizer report, leak or hang, leaving the input in build-fuzz/artifacts/.
#   fuzz/run.sh            # 60 s per target
#   fuzz/run.sh 10         # 10 s per target
#   fuzz/run.sh 30 sample  # one target
# A crash found becomes a regression: put its input in fuzz/regressions/<target>/ (the test
# FuzzRegressions.EachInputIsHandled replays them in every build).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-${SATDEM_FUZZ_SECONDS:-60}}
TARGETS=${2:-"scenario sample checkpoint"}
BUILD=${SATDEM_FUZZ_BUILD:-build-fuzz}
CXX=${SATDEM_FUZZ_CXX:-clang++}
JOBS=${SATDEM_FUZZ_JOBS:-2}
command -v "$CXX" > /dev/null || { echo "fuzz/run.sh: $CXX not found (apt-get install clang libclang-rt-14-dev)"; exit 1; }
VERSION=$(sed -n 's/^project(satdem VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
mkdir -p "$BUILD/obj" "$BUILD/artifacts"
# The compiler flags, in a response file that every compile and link reads. toml++ is used as
# the project uses it: Debian's compiled library (TOML_HEADER_ONLY=0), not its headers in debug
# mode, whose assertions fire on inputs the library then refuses properly (e.g. "[" + newline).
cat > "$BUILD/flags.rsp.new" <<FLAGS
-std=c++20 -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined
-Wall -Wextra -Wno-unknown-pragmas -Isrc -I/usr/include/eigen3 -DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1
"-DSATDEM_VERSION=\"$VERSION\"" "-DSATDEM_SOURCE_DIR=\"$PWD\""
FLAGS
cmp -s "$BUILD/flags.rsp.new" "$BUILD/flags.rsp" || mv "$BUILD/flags.rsp.new" "$BUILD/flags.rsp"
rm -f "$BUILD/flags.rsp.new"

# the library sources the parsers need (no CLI, no campaign or calibration drivers)
SOURCES=$(ls src/core/*.cpp src/io/*.cpp src/model/*.cpp src/neighbor/*.cpp src/sample/*.cpp src/state/*.cpp \
             src/engine/*.cpp src/loading/*.cpp src/scenario/scenario.cpp src/scenario/run.cpp \
             src/scenario/diagnostics.cpp)
object() { echo "$BUILD/obj/$(echo "$1" | tr / _).o"; }
echo "== fuzz: building with $CXX ($JOBS jobs)"
for src in $SOURCES; do
  obj=$(object "$src")
  # rebuild an object older than its source or than any header
  if [ ! -f "$obj" ] || [ "$BUILD/flags.rsp" -nt "$obj" ] ||
     [ -n "$(find src -name '*.[ch]pp' -newer "$obj" -print -quit)" ]; then
    echo "$CXX @$BUILD/flags.rsp -fsanitize=fuzzer-no-link -c $src -o $obj"
  fi
done | xargs -r -P "$JOBS" -I{} sh -c {}
OBJECTS=$(for src in $SOURCES; do object "$src"; done)
for t in $TARGETS; do
  # shellcheck disable=SC2086
  "$CXX" "@$BUILD/flags.rsp" -fsanitize=fuzzer "fuzz/${t}_fuzzer.cpp" $OBJECTS -ltomlplusplus -lfmt \
    -o "$BUILD/${t}_fuzzer"
done

[ "$SECONDS_EACH" -gt 0 ] || { echo "== fuzz: built, not run (0 s)"; exit 0; }
status=0
for t in $TARGETS; do
  echo "== fuzz: $t for $SECONDS_EACH s"
  mkdir -p "$BUILD/corpus/$t"
  # the first folder receives new inputs; the seed corpus and the regressions are only read
  # (git keeps no empty folder: a target without regressions has none in a fresh clone)
  dirs=("$BUILD/corpus/$t")
  for d in "fuzz/corpus/$t" "fuzz/regressions/$t"; do [ -d "$d" ] && dirs+=("$d"); done
  if ! "$BUILD/${t}_fuzzer" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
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
