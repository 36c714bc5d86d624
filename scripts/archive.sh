#!/usr/bin/env bash
# Copies finished run directories from runs/ (untracked, lost with the work tree) into results/runs/
# (tracked): their config, metrics, diagnostics and tests, never checkpoints. A run already archived is left as
# it is (archived files are never rewritten); unfinished runs are listed and left alone: a later
# session resumes them from their own checkpoints (`subgoal train --resume`, `subgoal study`).
set -euo pipefail
cd "$(dirname "$0")/.."
for run in runs/*/*/ runs/studies/*/trials/*/; do
  run=${run%/}
  [ -f "$run/config.yaml" ] || continue
  if [ ! -f "$run/test.json" ]; then
    echo "unfinished, not archived: $run"
    continue
  fi
  dest=results/$run
  if [ -f "$dest/test.json" ]; then
    continue
  fi
  mkdir -p "$dest"
  cp "$run"/config.yaml "$run"/metrics.csv "$run"/test*.json "$dest"/
  for extra in adopted.json diagnostics.csv; do
    if [ -f "$run/$extra" ]; then cp "$run/$extra" "$dest"/; fi
  done
  echo "archived: $dest"
done
for study in runs/studies/*/; do
  [ -f "$study/study.yaml" ] && mkdir -p "results/$study" && cp "$study/study.yaml" "results/$study/"
done
du -sh results/runs 2>/dev/null || true
