#!/bin/bash
# The impact run's speed (issue "Impact on a concrete slab", item 6): the shipped slab
# (scenarios/impact_slab.toml, about 3.2e5 spheres) through a simulated time, the wall time per
# stage, per step and per sphere-step, and an estimate for 1 ms from the measured steps.
#
#   bash bench/impact_speed.sh [--satdem BIN] [--time S] [--runs N] [--set KEY=VALUE ...]
#
# --time: simulated time [s] (default 1e-3, the item's target: about 4 minutes on the 2-core VM
# of 2026-12-21; 1e-4 for a quick look);
# --runs: repetitions (the median is printed; default 1); SIZE="LX LY LZ" in the environment
# sets another slab (then add --set 'sample.size_m=[...]' to match). The sample is generated once (the
# generator's time is printed too) and the runs read it with sample.file, so that they time the
# run's loop alone (the run's whole wall time, its set-up included, is printed too). An estimate
# from a short run is a lower bound of the 1 ms run: links break and fragments fly more later on,
# which costs neighbour work.
set -euo pipefail
BIN=build/satdem
T=1e-3
RUNS=1
SETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --satdem) BIN=$2; shift 2 ;;
    --time) T=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    *) echo "impact_speed.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
OUT=$(mktemp -d /tmp/satdem_impact_speed.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
SCEN=scenarios/impact_slab.toml
start=$(date +%s.%N)
# the scenario's slab: 0.61 x 0.61 x 0.178 m, radii 2-4 mm, compacity 0.6, seed 1 (its defaults)
"$BIN" sample generate --size ${SIZE:-0.61 0.61 0.178} --seed 1 --out "$OUT/slab.satdem" \
  > "$OUT/sample.log" 2>&1 ||
  { cat "$OUT/sample.log"; exit 1; }
gen=$(python3 -c "print(round($(date +%s.%N) - $start, 1))")
echo "generator: $gen s (wall, all cores)"
for i in $(seq "$RUNS"); do
  "$BIN" run "$SCEN" --out "$OUT/run$i" --quiet --no-plots --set "sample.file=$OUT/slab.satdem" \
    --set "test.duration_s=$T" --set output.vtk_every=0 "${SETS[@]}" > "$OUT/run$i.log" 2>&1 ||
    { cat "$OUT/run$i.log"; exit 1; }
done
python3 - "$OUT" "$RUNS" <<'EOF'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
rows = []
for i in range(1, runs + 1):
    s = json.load(open(f"{out}/run{i}/summary.json"))
    t = json.load(open(f"{out}/run{i}/timing.json"))
    rows.append((t["loop_wall_time_s"], t, s))
rows.sort(key=lambda r: r[0])
wall, t, s = rows[len(rows) // 2]
steps, n = s["steps"], s["spheres"]
dt = s["simulated_time_s"] / steps
per_step = wall / steps
print(f"spheres {n}, links {s['initial_links']}, time step {dt:.4g} s, {steps} steps "
      f"({s['simulated_time_s'] * 1e3:.3g} ms), broken links {s['broken_links']}")
print(f"loop wall {wall:.1f} s (median of {runs}): {per_step * 1e3:.1f} ms per step, "
      f"{per_step / n * 1e6:.3f} us per sphere-step; stages " +
      ", ".join(f"{k} {v:.1f} s" for k, v in t["stages_s"].items() if k != "steps"))
print(f"whole run {t['wall_time_s']:.1f} s (set-up included); neighbour searches "
      f"{t['neighbor_searches']}, list changes {t['neighbor_rebuilds']}, Lanczos runs of the guard "
      f"{t['guards']['stability_limit_runs']}")
if s["simulated_time_s"] < 0.99e-3:
    print(f"1 ms at this rate: {1e-3 / dt * per_step:.0f} s ({1e-3 / dt:.0f} steps)")
EOF
