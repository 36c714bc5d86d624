#!/usr/bin/env bash
# The main job with sensible defaults: train RCVL, the thesis's algorithm, on FourRooms 15x15 for
# 10,000 episodes (its 25k protocol halved and more, to finish in minutes), print the 1000-episode
# test table, write learning curves, and draw a test episode's subgoal path (PNG) and walk (GIF).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
OUT=${OUT:-runs/demo-rcvl-FourRooms-15x15}
if [ -f "$OUT/config.yaml" ]; then
  .venv/bin/subgoal train --resume "$OUT"
else
  # the low level's gradient steps in a second process: one run on two cores, the same results
  .venv/bin/subgoal train --algo rcvl --env FourRooms-15x15 --episodes 10000 --seed 0 \
    --set protocol.update_process=true --out "$OUT"
fi
.venv/bin/subgoal plot "$OUT" --out "$OUT/learning-curves.png"
.venv/bin/subgoal render "$OUT" --episodes 1
