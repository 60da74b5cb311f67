#!/usr/bin/env bash
# Side-by-side timing of satdem and YADE's CPM concrete law on comparable samples.
#
#   bench/compare_yade.sh [--runs N] [--steps S] [--scales "1 2"] [--threads "1 2"]
#                         [--laws "elastic saturated"] [--bench PATH] [--csv FILE]
#
# For each scale (1: the default 70x70x140 mm sample, radii 2-4 mm, about 3,300 spheres;
# 2: every edge doubled, about 8x the spheres) and each thread count, runs N rounds; a round runs
# satdem_bench once per law and the YADE anchor ($YADE_ANCHOR, by default ../shared/anchors/yade_cpm_bench.py beside the
# checkout) once, alternated, so that both see the same load of the machine.
# Steps: S at scale 1 (default 1000) and max(100, S / scale^3) at larger scales, the same for both
# engines. satdem's sample is generated once per scale (satdem_bench --write-sample) and loaded
# by every run; YADE memoizes its packings in /tmp/yade_packings.sqlite (packing is not timed).
#
# Prints the medians of microseconds per step and million interaction-steps per second, and the
# ratio satdem / YADE of interaction-steps per second, per scale, law and thread count. Two
# counts of interactions are given for satdem: "all" (links + every contact candidate of its
# Verlet list, which the force loop visits) and "real" (links + touching contacts), the latter
# being what YADE's countReal() counts. The ratios use "real". Both wall time and CPU time are
# reported (YADE's through yade_cpu_wrapper.py, which runs the anchor unchanged): on a loaded
# machine the wall time of a one-thread run includes waits for a core, its CPU time does not.
# OMP_WAIT_POLICY and other OpenMP variables are inherited by both engines.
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
anchor="${YADE_ANCHOR:-$root/../shared/anchors/yade_cpm_bench.py}"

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

policy="${OMP_WAIT_POLICY:-default}"  # inherited by both engines; passive helps on a loaded machine
mkdir -p "$here/results"
[ -n "$csv" ] || csv="$here/results/compare_$(date +%Y%m%d_%H%M%S).csv"
work="$(mktemp -d /tmp/satdem_compare.XXXXXX)"
trap 'rm -rf "$work"' EXIT
cp "$anchor" "$work/yade_cpm_bench.py"
cp "$here/yade_cpu_wrapper.py" "$work/"
samples="${SATDEM_SAMPLE_CACHE:-/tmp/satdem_bench_samples}"
mkdir -p "$samples"

steps_for() {  # steps at a scale: S / scale^3, at least 100
  python3 -c "import sys; s=float(sys.argv[2]); print(max(100, int(round(int(sys.argv[1]) / s**3))))" "$steps" "$1"
}
field() {  # value of key=... in a line
  echo "$2" | tr ' ' '\n' | sed -n "s/^$1=//p" | head -n1
}

echo "run,scale,threads,engine,law,spheres,interactions,real_interactions,steps,us_per_step,Minteraction_steps_per_s,Mreal_interaction_steps_per_s,cpu_us_per_step,Mreal_interaction_steps_per_cpu_s,load1,omp_wait_policy" >"$csv"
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
        echo "$r,$scale,$t,satdem,$law,$(field spheres "$line"),$(field interactions "$line"),$(field real_interactions "$line"),$n,$(field us_per_step "$line"),$(field Minteraction_steps_per_s "$line"),$(field Mreal_interaction_steps_per_s "$line"),$(field cpu_us_per_step "$line"),$(field Mreal_interaction_steps_per_cpu_s "$line"),$load,$policy" >>"$csv"
      done
      out="$(cd "$work" && OMP_NUM_THREADS=$t yade -n -x -j"$t" yade_cpu_wrapper.py "$n" "$scale" 2>/dev/null | grep '^YADE_')"
      echo "$out" >&2
      line="$(echo "$out" | grep '^YADE_CPM ')"
      cpu="$(echo "$out" | grep '^YADE_CPU ')"
      m="$(field Minteraction_steps_per_s "$line")"
      ni="$(field interactions "$line")"
      echo "$r,$scale,$t,yade,cpm,$(field spheres "$line"),$ni,$ni,$n,$(field us_per_step "$line"),$m,$m,$(field cpu_us_per_step "$cpu"),$(field Minteraction_steps_per_cpu_s "$cpu"),$load,$policy" >>"$csv"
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
print(f"# medians of {max(int(r['run']) for r in rows)} runs (OMP_WAIT_POLICY={rows[0]['omp_wait_policy']}); load1 = 1-minute load "
      "average at the start of each round; Mis/s = million interaction-steps per second of wall time, "
      "Mis/cpu-s per CPU second (all threads); ratios = satdem / YADE of the 'real' counts")
print(f"{'scale':>5} {'thr':>3} {'engine':>6} {'law':>9} {'spheres':>8} {'real':>8} {'us/step':>10} {'Mis/s':>8} "
      f"{'ratio':>6} {'cpu_us/st':>10} {'Mis/cpu-s':>9} {'ratio':>6} {'load1':>5}")
for (scale, t, eng, law), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2] != "yade", kv[0][3])):
    y = groups.get((scale, t, "yade", "cpm"))
    yw = med(x["Mreal_interaction_steps_per_s"] for x in y) if y else float("nan")
    yc = med(x["Mreal_interaction_steps_per_cpu_s"] for x in y) if y else float("nan")
    mw, mc = med(x["Mreal_interaction_steps_per_s"] for x in rs), med(x["Mreal_interaction_steps_per_cpu_s"] for x in rs)
    print(f"{scale:5g} {t:3d} {eng:>6} {law:>9} {int(med(x['spheres'] for x in rs)):8d} "
          f"{med(x['real_interactions'] for x in rs):8.0f} {med(x['us_per_step'] for x in rs):10.1f} {mw:8.3f} {mw / yw:6.2f} "
          f"{med(x['cpu_us_per_step'] for x in rs):10.1f} {mc:9.3f} {mc / yc:6.2f} {med(x['load1'] for x in rs):5.2f}")
# per-round ratios (each satdem run against the YADE run of its own round), then their median
print("# median of the per-round ratios satdem/YADE (wall, cpu)")
for (scale, t, eng, law), rs in sorted(groups.items()):
    if eng == "yade": continue
    y = {x["run"]: x for x in groups.get((scale, t, "yade", "cpm"), [])}
    rw = [float(x["Mreal_interaction_steps_per_s"]) / float(y[x["run"]]["Mreal_interaction_steps_per_s"]) for x in rs if x["run"] in y]
    rc = [float(x["Mreal_interaction_steps_per_cpu_s"]) / float(y[x["run"]]["Mreal_interaction_steps_per_cpu_s"]) for x in rs if x["run"] in y]
    if rw:
        print(f"scale {scale:g} threads {t} {law}: wall {statistics.median(rw):.2f} (min {min(rw):.2f}, max {max(rw):.2f}), "
              f"cpu {statistics.median(rc):.2f} (min {min(rc):.2f}, max {max(rc):.2f})")
print("# speed-up 2 threads / 1 thread (ratio of median wall us/step)")
for (scale, t, eng, law), rs in sorted(groups.items()):
    if t != 1 or (scale, 2, eng, law) not in groups: continue
    s1 = med(x["us_per_step"] for x in rs); s2 = med(x["us_per_step"] for x in groups[(scale, 2, eng, law)])
    print(f"scale {scale:g} {eng} {law}: {s1 / s2:.2f}x")
EOF
echo "# CSV: $csv" >&2
