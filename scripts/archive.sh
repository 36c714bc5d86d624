#!/usr/bin/env bash
# Copies finished run directories from runs/ (untracked, lost with the work tree) into results/runs/
# (tracked): their config, metrics, diagnostics and tests, never checkpoints. A run already archived is left as
# it is (archived files are never rewritten); unfinished runs are listed and left alone: a later
# session resumes them from their own checkpoints (`subgoal train --resume`, `subgoal study`).
# Each run is copied into a temporary folder beside its destination and renamed into place whole, so an
# archive killed half-way leaves no partial run that a later archive would take for finished.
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
  if [ -e "$dest" ]; then
    echo "a partial archive, left alone (remove it to archive the run again): $dest"
    continue
  fi
  staging=$(dirname "$dest")/.$(basename "$dest").archiving
  rm -rf "$staging"
  mkdir -p "$staging"
  cp "$run"/config.yaml "$run"/metrics.csv "$run"/test*.json "$staging"/
  for extra in adopted.json diagnostics.csv options.json; do
    if [ -f "$run/$extra" ]; then cp "$run/$extra" "$staging"/; fi
  done
  mv -T "$staging" "$dest"
  echo "archived: $dest"
done
for study in runs/studies/*/; do
  [ -f "$study/study.yaml" ] && mkdir -p "results/$study" && cp "$study/study.yaml" "results/$study/"
done
du -sh results/runs 2>/dev/null || true
