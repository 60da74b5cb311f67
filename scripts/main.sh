#!/usr/bin/env bash
# The main job: sets up, builds, and runs the paper's campaign (`satdem reproduce`) on the
# embedded default sample and parameters, with the recommended model and the printed law beside
# it, into out/reproduce (figures, report.md, summary.json; out/reproduce/printed_law).
#   scripts/main.sh                       # the full campaign, both laws (about 8 minutes on 2 cores)
#   scripts/main.sh --quick               # a reduced campaign, about 2 minutes
#   scripts/main.sh --law recommended     # the recommended model alone
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build/satdem reproduce --out out/reproduce --force "$@"
