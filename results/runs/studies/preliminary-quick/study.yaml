name: preliminary-quick
description: Does preliminary acquisition with 5,000 samples lift RCVL's success at
  5k episodes (thesis Fig. 5.8c)? FourRooms 15x15, 0 vs 5,000 samples, 2 seeds, 5,000
  training episodes.
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 2
episodes: 5000
grid:
  agent.preliminary.samples:
  - 0
  - 5000
