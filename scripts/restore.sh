#!/usr/bin/env bash
# The reverse of scripts/archive.sh: copies the archived runs and studies of results/runs/ (tracked) back into
# runs/ (where training and studies write) without overwriting anything there, so that `subgoal study NAME`
# skips the finished trials and resumes the unfinished ones from their checkpoints on a fresh clone.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p runs
cp -rn results/runs/. runs/
echo "restored results/runs -> runs (existing files kept)"
