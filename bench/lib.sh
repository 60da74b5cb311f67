# Shared by bench/scaling.sh and bench/parts.sh (sourced): finding satdem_bench, the sample
# cache, and reading the key=value fields of its output line.

# find_bench NAME: keeps $bench if set (--bench or SATDEM_BENCH), else the first of
# build-bench/ and build/ that holds satdem_bench; exits with a message naming NAME if none.
find_bench() {
  if [ -z "$bench" ]; then
    for b in "$root/build-bench/satdem_bench" "$root/build/satdem_bench"; do
      if [ -x "$b" ]; then bench="$b"; break; fi
    done
  fi
  [ -n "$bench" ] && [ -x "$bench" ] || { echo "$1: satdem_bench not found (build it, or pass --bench)" >&2; exit 1; }
}

# The samples, one file per scale, generated once: $SATDEM_SAMPLE_CACHE or /tmp/satdem_bench_samples.
samples="${SATDEM_SAMPLE_CACHE:-/tmp/satdem_bench_samples}"
sample_file() { echo "$samples/scale_$1.satdem"; }

# ensure_sample SCALE: generates the sample of that scale if missing (2 threads) and prints
# satdem_bench's SATDEM_SAMPLE line (with pack_s, the generation time); prints nothing if cached.
ensure_sample() {
  mkdir -p "$samples"
  local f
  f="$(sample_file "$1")"
  if [ ! -f "$f" ]; then
    echo "# generating sample at scale $1 -> $f" >&2
    OMP_NUM_THREADS=2 "$bench" --scale "$1" --write-sample "$f"
  fi
}

# field KEY LINE: the value of KEY=... in a line of key=value pairs.
field() { echo "$2" | tr ' ' '\n' | sed -n "s/^$1=//p" | head -n1; }
