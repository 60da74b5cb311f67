#!/usr/bin/env bash
# The main job on the embedded default: sets up, builds, and runs the default scenario
# (the paper's sample and its statistics) into out/sample.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build/satdem run scenarios/sample.toml --out out/sample --force
