#!/usr/bin/env bash
# Copies run directories from runs/ (untracked, lost with the work tree) into results/runs/ (tracked):
# for a finished run its config, metrics and tests; for an unfinished one everything, checkpoints
# included, so that a later session can continue it with `subgoal train --resume results/runs/...`.
set -euo pipefail
cd "$(dirname "$0")/.."
for run in runs/*/*/ runs/studies/*/trials/*/; do
  run=${run%/}
  [ -f "$run/config.yaml" ] || continue
  dest=results/$run
  rm -rf "$dest"
  mkdir -p "$dest"
  if [ -f "$run/test.json" ]; then
    cp "$run"/config.yaml "$run"/metrics.csv "$run"/test*.json "$dest"/
    if [ -f "$run/adopted.json" ]; then cp "$run/adopted.json" "$dest"/; fi
  else
    cp -r "$run"/. "$dest"/
    rm -rf "$dest/pictures"
  fi
done
for study in runs/studies/*/; do
  [ -f "$study/study.yaml" ] && mkdir -p "results/$study" && cp "$study/study.yaml" "results/$study/"
done
du -sh results/runs 2>/dev/null || true
