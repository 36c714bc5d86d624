#!/usr/bin/env bash
# Copies run directories from runs/ (untracked, lost with the work tree) into results/runs/ (tracked):
# for a finished run its config, metrics and tests. With --unfinished, an unfinished run is copied
# whole, checkpoints included (tens of MB each: once, not every session), so that a later session
# can continue it with `subgoal train --resume results/runs/...`; without it, unfinished runs are
# listed and left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
unfinished=false
[ "${1:-}" = --unfinished ] && unfinished=true
for run in runs/*/*/ runs/studies/*/trials/*/; do
  run=${run%/}
  [ -f "$run/config.yaml" ] || continue
  if [ ! -f "$run/test.json" ] && [ "$unfinished" = false ]; then
    echo "unfinished, not archived: $run"
    continue
  fi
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
