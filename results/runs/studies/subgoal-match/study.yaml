name: subgoal-match
description: 'RCVL with subgoals reached by exact pose (thesis) or by cell, FourRooms
  15x15, 3,000 episodes, 2 seeds, 200-episode test (the pose trials are the quick
  main comparison''s RCVL trials). Its greedy episodes spend at most H_h proposals
  (agent.test_budget_factor: 1; the default is 2).'
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 2
episodes: 3000
set:
  protocol.test_episodes: 200
  agent.low.lr: 0.0003
  agent.high.lr: 0.0003
  agent.high.updates_per_episode: 5
  agent.test_budget_factor: 1
grid:
  agent.subgoal_match:
  - pose
  - cell
