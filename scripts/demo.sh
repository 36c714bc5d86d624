#!/usr/bin/env bash
# The main job with sensible defaults: train DDQN+HER on the Empty room, print the
# 1000-episode test table, write learning curves and an episode GIF.
# (Becomes RCVL on FourRooms 15x15 once the hierarchical algorithms land.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
OUT=${OUT:-runs/demo-ddqn-her-Empty-15x15}
if [ -f "$OUT/config.yaml" ]; then
  .venv/bin/subgoal train --resume "$OUT"
else
  .venv/bin/subgoal train --algo ddqn-her --env Empty-15x15 --episodes 3000 --seed 0 --out "$OUT"
fi
.venv/bin/subgoal plot "$OUT" --out "$OUT/learning-curves.png"
.venv/bin/subgoal render "$OUT" --episodes 1
