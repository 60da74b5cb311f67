#!/usr/bin/env bash
# Scaling of the engine with the number of spheres (issue 6 item 3): satdem_bench on samples of
# about 1e4, 1e5 and 1e6 spheres (count ~ 3300 scale^3), elastic law, walls, damping.
#
#   bench/scaling.sh [--runs N] [--scales "1 1.447 3.116 6.71"] [--threads "1"] [--warmup W]
#                    [--law elastic] [--bench PATH] [--csv FILE]
#
# Each sample is generated once (satdem_bench --write-sample, generation time reported) into
# $SATDEM_SAMPLE_CACHE (default /tmp/satdem_bench_samples) and loaded by every run. Steps per
# run are chosen for about 6e6 interaction-steps (at least 10). Prints, per scale and thread
# count, the medians of wall and CPU microseconds per step, nanoseconds per interaction-step
# (CPU and wall), peak RSS of the engine, bytes per sphere (RSS) and the capacity of the arrays.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
runs=3
scales="1 1.447 3.116 6.71"
threads="1"
warmup=20
law=elastic
bench="${SATDEM_BENCH:-}"
csv=""
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --scales) scales="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --warmup) warmup="$2"; shift 2 ;;
    --law) law="$2"; shift 2 ;;
    --bench) bench="$2"; shift 2 ;;
    --csv) csv="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "scaling.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
source "$here/lib.sh"
find_bench scaling.sh
mkdir -p "$here/results"
[ -n "$csv" ] || csv="$here/results/scaling_$(date +%Y%m%d_%H%M%S).csv"

cols="spheres links us_per_step cpu_us_per_step ns_per_interaction_step peak_rss_engine_MiB engine_bytes_per_sphere particles_MiB links_capacity_MiB contacts_capacity_MiB setup_s interaction_radius_s"
echo "run,scale,threads,law,steps,load1,omp_wait_policy,pack_s,$(echo $cols | tr ' ' ',')" >"$csv"
declare -A pack
for scale in $scales; do
  out="$(ensure_sample "$scale")"
  [ -z "$out" ] || echo "$out" >&2
  pack[$scale]="$(field pack_s "$out")"
done
for r in $(seq 1 "$runs"); do
  for scale in $scales; do
    sfile="$(sample_file "$scale")"
    n="$(python3 -c "import sys; print(max(10, int(6e6 / (6 * 3300 * float(sys.argv[1])**3))))" "$scale")"
    for t in $threads; do
      load="$(cut -d' ' -f1 /proc/loadavg)"
      line="$(OMP_NUM_THREADS=$t "$bench" --sample "$sfile" --steps "$n" --warmup "$warmup" --law "$law" | grep '^SATDEM ')"
      echo "$line" >&2
      row="$r,$scale,$t,$law,$n,$load,${OMP_WAIT_POLICY:-default},${pack[$scale]}"
      for c in $cols; do row="$row,$(field "$c" "$line")"; done
      echo "$row" >>"$csv"
    done
  done
done
python3 - "$csv" <<'EOF' | tee "$csv.summary.txt"
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
med = lambda rs, k: statistics.median(float(r[k]) for r in rs)
g = {}
for r in rows: g.setdefault((float(r["scale"]), int(r["threads"])), []).append(r)
print(f"# medians of {max(int(r['run']) for r in rows)} runs, law {rows[0]['law']}, OMP_WAIT_POLICY={rows[0]['omp_wait_policy']}")
print(f"{'scale':>6} {'thr':>3} {'spheres':>8} {'links':>8} {'us/step':>10} {'cpu us/st':>10} {'ns/is wall':>10} {'ns/is cpu':>9} "
      f"{'peakMiB':>8} {'B/sphere':>8} {'arrays B/sph':>12} {'load1':>5}")
for (s, t), rs in sorted(g.items()):
    n, l = med(rs, "spheres"), med(rs, "links")
    cpu = med(rs, "cpu_us_per_step")
    arrays = (med(rs, "particles_MiB") + med(rs, "links_capacity_MiB") + med(rs, "contacts_capacity_MiB")) * 1048576 / n
    print(f"{s:6g} {t:3d} {n:8.0f} {l:8.0f} {med(rs, 'us_per_step'):10.1f} {cpu:10.1f} {med(rs, 'ns_per_interaction_step'):10.2f} "
          f"{1e3 * cpu / l:9.2f} {med(rs, 'peak_rss_engine_MiB'):8.1f} {med(rs, 'engine_bytes_per_sphere'):8.0f} {arrays:12.0f} "
          f"{med(rs, 'load1'):5.2f}")
EOF
echo "# CSV: $csv" >&2
