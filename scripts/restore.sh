#!/usr/bin/env bash
# The reverse of scripts/archive.sh: copies the archived runs and studies of results/runs/ (tracked) back into
# runs/ (where training and studies write) without overwriting anything there, so that `subgoal study NAME`
# skips the finished trials on a fresh clone and runs the others.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p runs
cp -rn results/runs/. runs/
echo "restored results/runs -> runs (existing files kept)"
