#!/usr/bin/env bash
# The parts of a step against the number of spheres (issue 6 item 3: "no part of a step is worse
# than linear"): satdem_bench on the samples of bench/scaling.sh (about 1e4, 1e5, 1e6 spheres),
# one thread, two runs per round and sample, read from the bench's stage timers
# (Simulation::stage_times, wall time):
#   step     steps without a rebuild: the force stage (Verlet check, links, contacts, the gather
#            per sphere, the wall contacts), the integration, the walls' motion and servo;
#   rebuild  steps with a full neighbour rebuild forced at every step (--rebuild-every 1): the
#            cell search, the merge with the kept contacts and the per-sphere adjacency.
#
#   bench/parts.sh [--runs N] [--scales "1.447 3.116 6.71"] [--law elastic] [--bench PATH]
#                  [--csv FILE]
#
# Samples come from $SATDEM_SAMPLE_CACHE (default /tmp/satdem_bench_samples), generated there
# if missing, as bench/scaling.sh does. Prints the medians of microseconds per step of each
# part, and the same per sphere (ns), whose constancy across sizes is the linearity claim.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
runs=3
scales="1.447 3.116 6.71"
law=elastic
bench="${SATDEM_BENCH:-}"
csv=""
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --scales) scales="$2"; shift 2 ;;
    --law) law="$2"; shift 2 ;;
    --bench) bench="$2"; shift 2 ;;
    --csv) csv="$2"; shift 2 ;;
    -h|--help) sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "parts.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
source "$here/lib.sh"
find_bench parts.sh
mkdir -p "$here/results"
[ -n "$csv" ] || csv="$here/results/parts_$(date +%Y%m%d_%H%M%S).csv"
for scale in $scales; do ensure_sample "$scale" >&2; done
echo "run,scale,part,steps,load1,spheres,links,neighbor_rebuilds,us_per_step,stage_forces_us,stage_integrate_us,stage_walls_us,stage_neighbors_us" >"$csv"
for r in $(seq 1 "$runs"); do
  for scale in $scales; do
    sfile="$(sample_file "$scale")"
    # about 6e6 interaction-steps for the step runs, about 1e6 sphere-rebuilds for the rebuild
    # runs (at least 10 and 5 steps)
    n="$(python3 -c "import sys; print(max(10, int(6e6 / (6 * 3300 * float(sys.argv[1])**3))))" "$scale")"
    nr="$(python3 -c "import sys; print(max(5, int(1e6 / (3300 * float(sys.argv[1])**3))))" "$scale")"
    for part in step rebuild; do
      case "$part" in
        step) args=(--steps "$n") ;;
        rebuild) args=(--rebuild-every 1 --steps "$nr") ;;
      esac
      load="$(cut -d' ' -f1 /proc/loadavg)"
      line="$(OMP_NUM_THREADS=1 "$bench" --sample "$sfile" --warmup 10 --law "$law" "${args[@]}" | grep '^SATDEM ')"
      echo "$line" >&2
      row="$r,$scale,$part,$(field steps "$line"),$load"
      for c in spheres links neighbor_rebuilds us_per_step stage_forces_us stage_integrate_us stage_walls_us stage_neighbors_us; do
        row="$row,$(field "$c" "$line")"
      done
      echo "$row" >>"$csv"
    done
  done
done
python3 - "$csv" <<'PY' | tee "$csv.summary.txt"
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
g = {}
for r in rows: g.setdefault((float(r["scale"]), r["part"]), []).append(r)
med = lambda rs, k: statistics.median(float(r[k]) for r in rs)
print(f"# medians of {max(int(r['run']) for r in rows)} runs, 1 thread, wall time per step from the stage timers; "
      "rebuild = one full neighbour rebuild; ns/sph = per sphere")
print(f"{'scale':>6} {'spheres':>8} {'links':>8} {'step us':>10} {'forces us':>10} {'integ us':>9} {'walls us':>8} "
      f"{'rebuild us':>10} {'forces ns/sph':>13} {'integ ns/sph':>12} {'rebuild ns/sph':>14} {'load1':>5}")
for s in sorted({k[0] for k in g}):
    st, rb = g[(s, "step")], g[(s, "rebuild")]
    n, l = med(st, "spheres"), med(st, "links")
    f, i, w = med(st, "stage_forces_us"), med(st, "stage_integrate_us"), med(st, "stage_walls_us")
    reb = med(rb, "stage_neighbors_us")  # per step, one rebuild per step
    load = statistics.median(float(r["load1"]) for r in st + rb)
    print(f"{s:6g} {n:8.0f} {l:8.0f} {med(st, 'us_per_step'):10.1f} {f:10.1f} {i:9.1f} {w:8.1f} {reb:10.1f} "
          f"{1e3 * f / n:13.1f} {1e3 * i / n:12.1f} {1e3 * reb / n:14.1f} {load:5.2f}")
PY
echo "# CSV: $csv" >&2
