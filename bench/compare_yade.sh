#!/usr/bin/env bash
# Side-by-side timing of satdem and YADE's CPM concrete law on comparable samples.
#
#   bench/compare_yade.sh [--runs N] [--steps S] [--scales "1 2"] [--threads "1 2"]
#                         [--laws "elastic saturated"] [--bench PATH] [--csv FILE]
#
# For each scale (1: the default 70x70x140 mm sample, radii 2-4 mm, about 3,300 spheres;
# 2: every edge doubled, about 8x the spheres) and each thread count, runs N rounds; a round runs
# satdem_bench once per law and the YADE anchor (/work/shared/anchors/yade_cpm_bench.py, or
# $YADE_ANCHOR) once, alternated, so that both see the same load of this shared machine.
# Steps: S at scale 1 (default 1000) and max(100, S / scale^3) at larger scales, the same for both
# engines. satdem's sample is generated once per scale (satdem_bench --write-sample) and loaded
# by every run; YADE memoizes its packings in /tmp/yade_packings.sqlite (packing is not timed).
#
# Prints the medians of microseconds per step and million interaction-steps per second, and the
# ratio satdem / YADE of interaction-steps per second, per scale, law and thread count. Two
# counts of interactions are given for satdem: "all" (links + every contact candidate of its
# Verlet list, which the force loop visits) and "real" (links + touching contacts), the latter
# being what YADE's countReal() counts. The ratio of the headline uses "real".
# Writes every run to a CSV (default bench/results/compare_<date>.csv) and the medians to
# <csv>.summary.txt.
#
# YADE is a benchmark-only tool, not a dependency of satdem: install it by hand
# (Debian/Ubuntu: apt-get install -y yade). This script fails with a message if it is missing.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
runs=5
steps=1000
scales="1 2"
threads="1 2"
laws="elastic saturated"
bench="${SATDEM_BENCH:-}"
csv=""
anchor="${YADE_ANCHOR:-/work/shared/anchors/yade_cpm_bench.py}"

usage() { sed -n '2,25p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --scales) scales="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --laws) laws="$2"; shift 2 ;;
    --bench) bench="$2"; shift 2 ;;
    --csv) csv="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "compare_yade.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

if ! command -v yade >/dev/null 2>&1; then
  echo "compare_yade.sh: 'yade' is not on PATH. YADE is needed for this comparison only (it is not" >&2
  echo "a satdem dependency): install it with 'apt-get install -y yade' (Debian/Ubuntu) and rerun." >&2
  exit 1
fi
if [ ! -f "$anchor" ]; then
  echo "compare_yade.sh: YADE anchor script '$anchor' not found (set YADE_ANCHOR)" >&2
  exit 1
fi
if [ -z "$bench" ]; then
  for b in "$root/build-bench/satdem_bench" "$root/build/satdem_bench"; do
    if [ -x "$b" ]; then bench="$b"; break; fi
  done
fi
if [ -z "$bench" ] || [ ! -x "$bench" ]; then
  echo "compare_yade.sh: satdem_bench not found; build it first:" >&2
  echo "  cmake -S $root -B $root/build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release && ninja -C $root/build-bench satdem_bench" >&2
  exit 1
fi

mkdir -p "$here/results"
[ -n "$csv" ] || csv="$here/results/compare_$(date +%Y%m%d_%H%M%S).csv"
work="$(mktemp -d /tmp/satdem_compare.XXXXXX)"
trap 'rm -rf "$work"' EXIT
cp "$anchor" "$work/yade_cpm_bench.py"
samples="${SATDEM_SAMPLE_CACHE:-/tmp/satdem_bench_samples}"
mkdir -p "$samples"

steps_for() {  # steps at a scale: S / scale^3, at least 100
  python3 -c "import sys; s=float(sys.argv[2]); print(max(100, int(round(int(sys.argv[1]) / s**3))))" "$steps" "$1"
}
field() {  # value of key=... in a line
  echo "$2" | tr ' ' '\n' | sed -n "s/^$1=//p" | head -n1
}

echo "run,scale,threads,engine,law,spheres,interactions,real_interactions,steps,us_per_step,Minteraction_steps_per_s,Mreal_interaction_steps_per_s,load1" >"$csv"
echo "# $(date -Is) $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?') $(yade --version 2>/dev/null | tail -n1)" >&2
echo "# bench=$bench csv=$csv" >&2

for scale in $scales; do
  sfile="$samples/scale_${scale}.satdem"
  if [ ! -f "$sfile" ]; then
    echo "# generating satdem sample at scale $scale -> $sfile" >&2
    OMP_NUM_THREADS=2 "$bench" --scale "$scale" --write-sample "$sfile" >&2
  fi
  n="$(steps_for "$scale")"
  for r in $(seq 1 "$runs"); do
    for t in $threads; do
      load="$(cut -d' ' -f1 /proc/loadavg)"
      for law in $laws; do
        line="$(OMP_NUM_THREADS=$t "$bench" --scale "$scale" --steps "$n" --law "$law" --sample "$sfile" | grep '^SATDEM ')"
        echo "$line" >&2
        echo "$r,$scale,$t,satdem,$law,$(field spheres "$line"),$(field interactions "$line"),$(field real_interactions "$line"),$n,$(field us_per_step "$line"),$(field Minteraction_steps_per_s "$line"),$(field Mreal_interaction_steps_per_s "$line"),$load" >>"$csv"
      done
      line="$(cd "$work" && OMP_NUM_THREADS=$t yade -n -x -j"$t" yade_cpm_bench.py "$n" "$scale" 2>/dev/null | grep '^YADE_CPM ')"
      echo "$line" >&2
      m="$(field Minteraction_steps_per_s "$line")"
      ni="$(field interactions "$line")"
      echo "$r,$scale,$t,yade,cpm,$(field spheres "$line"),$ni,$ni,$n,$(field us_per_step "$line"),$m,$m,$load" >>"$csv"
    done
  done
done

python3 - "$csv" <<'EOF' | tee "$csv.summary.txt"
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
med = lambda xs: statistics.median(float(x) for x in xs)
groups = {}
for r in rows:
    groups.setdefault((float(r["scale"]), int(r["threads"]), r["engine"], r["law"]), []).append(r)
print(f"# medians of {max(int(r['run']) for r in rows)} runs; load1 = 1-minute load average at the start of each round")
print(f"{'scale':>5} {'thr':>3} {'engine':>6} {'law':>9} {'spheres':>8} {'inter':>8} {'real':>8} {'us/step':>10} "
      f"{'Mis/s all':>10} {'Mis/s real':>10} {'ratio real':>10} {'ratio all':>9} {'load1':>5}")
for (scale, t, eng, law), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2] != "yade", kv[0][3])):
    y = groups.get((scale, t, "yade", "cpm"))
    ya = med(x["Mreal_interaction_steps_per_s"] for x in y) if y else float("nan")
    ma, mr = med(x["Minteraction_steps_per_s"] for x in rs), med(x["Mreal_interaction_steps_per_s"] for x in rs)
    print(f"{scale:5g} {t:3d} {eng:>6} {law:>9} {int(med(x['spheres'] for x in rs)):8d} {med(x['interactions'] for x in rs):8.0f} "
          f"{med(x['real_interactions'] for x in rs):8.0f} {med(x['us_per_step'] for x in rs):10.1f} {ma:10.3f} {mr:10.3f} "
          f"{mr / ya:10.2f} {ma / ya:9.2f} {med(x['load1'] for x in rs):5.2f}")
# speed-up from the second thread, per engine and law
print("# speed-up 2 threads / 1 thread (median us/step ratio)")
for (scale, t, eng, law), rs in sorted(groups.items()):
    if t != 1 or (scale, 2, eng, law) not in groups: continue
    s1 = med(x["us_per_step"] for x in rs); s2 = med(x["us_per_step"] for x in groups[(scale, 2, eng, law)])
    print(f"scale {scale:g} {eng} {law}: {s1 / s2:.2f}x")
EOF
echo "# CSV: $csv" >&2
