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
  # on two cores the low level's gradient steps run in a second process: the same results, sooner
  .venv/bin/subgoal train --algo rcvl --env FourRooms-15x15 --episodes 10000 --seed 0 --out "$OUT"
fi
.venv/bin/subgoal plot "$OUT" --out "$OUT/learning-curves.png"
.venv/bin/subgoal render "$OUT" --episodes 1
