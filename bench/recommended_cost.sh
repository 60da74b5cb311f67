#!/bin/bash
# The recommended model's cost against the printed law's, one binary, one thread, the same sample
# (the recommended model's 10-link sample; the printed law's keys with it, so only the law's work
# differs): the uniaxial compression scenario to 0.05 % of strain, dry (the distortion only: a dry
# run skips the water) and saturated (the distortion and the pore water), alternated N times.
# Prints the median force-stage time per step of each and the median of the per-round ratios.
#   bench/recommended_cost.sh [N] [SATDEM]      (bench/RESULTS.md, "The recommended model's cost")
set -euo pipefail
N=${1:-5}
root=$(cd "$(dirname "$0")/.." && pwd)
satdem=${2:-$root/build/satdem}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$satdem" run "$root/scenarios/sample.toml" --out "$work/sample" -q >/dev/null
common=(--set "sample.file=$work/sample/sample.satdem" --set test.max_axial_strain=0.0005 -q -j 1 --force)
printed=(--variant "$root/scenarios/variants/printed_law.toml" --set sample.links_per_sphere=10
         --set "material.params_file=$root/params/r30a7_compaction.toml" --set link.shear_compaction=0
         --set time.step_estimate=spring_sum --set time.safety_factor=0.95)
per_step() {  # forces-stage seconds per step of the run in $1
  python3 -c "import json,sys; t=json.load(open(sys.argv[1]+'/timing.json')); print(t['stages_s']['forces']/t['stages_s']['steps'])" "$1"
}
for sr in 0 1; do
  for i in $(seq "$N"); do
    "$satdem" run "$root/scenarios/uniaxial_compression.toml" --out "$work/p" "${common[@]}" "${printed[@]}" --set material.saturation=$sr
    "$satdem" run "$root/scenarios/uniaxial_compression.toml" --out "$work/r" "${common[@]}" --set material.saturation=$sr
    echo "$(per_step "$work/p") $(per_step "$work/r")"
  done | python3 -c "
import sys, statistics as st
r = [tuple(map(float, l.split())) for l in sys.stdin]
p = [a for a, _ in r]; q = [b for _, b in r]
print(f'S_r = $sr: printed law {1e6*st.median(p):.1f} us/step, recommended {1e6*st.median(q):.1f} us/step, '
      f'ratio median {st.median([b/a for a, b in r]):.2f} (min {min(b/a for a, b in r):.2f}, max {max(b/a for a, b in r):.2f}), {len(r)} rounds')"
done
