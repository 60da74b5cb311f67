#!/bin/bash
# The paper's campaign with the shear-enhanced compaction candidate (docs/CALIBRATION.md rows
# 23-28, docs/MODEL.md "Shear-enhanced compaction"): `satdem reproduce` with every run's keys set
# to the candidate's. Usage: scripts/reproduce_candidate.sh [OUT] [more reproduce options]
# (OUT defaults to out/reproduce_candidate in the repository; the satdem binary is build/satdem
# of the repository or $SATDEM).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(realpath -m "${1:-$root/out/reproduce_candidate}")  # OUT relative to where it is called
shift || true
cd "$root"  # the parameter file below is relative to the repository root
exec "${SATDEM:-build/satdem}" reproduce --out "$out" \
  --set sample.links_per_sphere=10 \
  --set material.params_file=params/r30a7_compaction.toml \
  --set material.water_model=pore_pressure \
  --set material.water_pairs=deformation \
  --set material.water_air_first=1 \
  --set time.step_estimate=spring_sum \
  --set time.safety_factor=0.95 \
  "$@"
