name: rcvl-thesis
description: 'RCVL as the thesis (`--preset thesis`: Tables A.1-A.4 and Algorithms
  4-7 as written, the original code''s choice where the thesis is silent; tests/test_presets.py
  lists every key and its source) in FourRooms and the Empty room 15x15, 25k episodes,
  5 seeds, the protocol of the main comparison (50 greedy evaluation episodes every
  50, a 1000-episode test). The main comparison''s RCVL trials share only the thesis''s
  four decision options: they trained with cell-matched subgoals, one-hot high-level
  inputs, actor and V steps on every fifth critic step, min(Q1, Q2) scoring and the
  current cell left out ("thesis decisions, our training").'
algos:
- rcvl
envs:
- FourRooms-15x15
- Empty-15x15
seeds: 5
preset: thesis
episodes: 25000
thesis:
  rcvl-FourRooms-15x15: success 0.96 at 25k, 0.97 at 50k, test 0.98 (Table 5.5)
  rcvl-Empty-15x15: 13.76 steps (Table 5.4)
