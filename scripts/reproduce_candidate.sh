#!/bin/bash
# The paper's campaign run twice, the printed law and the shear-enhanced compaction candidate
# (docs/CALIBRATION.md rows 23-32, docs/MODEL.md "Shear-enhanced compaction"), and the two side
# by side: OUT/printed_law and OUT/candidate are two `satdem reproduce` campaigns (the candidate's
# with every run's keys set to its own), OUT/comparison.md with OUT/cmp_*.png compares them
# (scripts/compare_campaigns.py). Usage: scripts/reproduce_candidate.sh [OUT] [reproduce options,
# given to both, e.g. --quick --force -j 2]. OUT defaults to out/reproduce_candidate in the
# repository and is relative to where the script is called; the satdem binary is the
# repository's build/satdem or $SATDEM.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(realpath -m "${1:-$root/out/reproduce_candidate}")
shift || true
satdem=$(realpath -m "${SATDEM:-$root/build/satdem}")
cd "$root"  # the parameter file below is relative to the repository root
"$satdem" reproduce --out "$out/printed_law" "$@"
"$satdem" reproduce --out "$out/candidate" \
  --set sample.links_per_sphere=10 \
  --set material.params_file=params/r30a7_compaction.toml \
  --set material.water_model=pore_pressure \
  --set material.water_pairs=deformation \
  --set material.water_air_first=1 \
  --set time.step_estimate=spring_sum \
  --set time.safety_factor=0.95 \
  "$@"
/usr/bin/python3 scripts/compare_campaigns.py "$out/printed_law" "$out/candidate" "$out"
