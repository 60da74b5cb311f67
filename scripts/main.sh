#!/usr/bin/env bash
# The main job: sets up, builds, and runs the paper's campaign (`satdem reproduce`) on the
# embedded default sample and parameters, into out/reproduce (figures, report.md, summary.json).
#   scripts/main.sh            # the full campaign
#   scripts/main.sh --quick    # a reduced campaign, about a minute
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build/satdem reproduce --out out/reproduce --force "$@"
