name: radius
description: "RCVL vicinity radius 1-5 low runs (thesis \xA75.3.1, Table 5.2, Fig.\
  \ 5.7). RCVL as the thesis otherwise (`--preset thesis`)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  radius=1: 5
  radius=2: 5
  radius=5: 5
preset: thesis
episodes: 25000
grid:
  agent.radius:
  - 1
  - 2
  - 3
  - 4
  - 5
thesis:
  rcvl-FourRooms-15x15-radius=1: 16.83 steps (Table 5.2)
  rcvl-FourRooms-15x15-radius=2: 17.52 steps (Table 5.2)
  rcvl-FourRooms-15x15-radius=3: 17.31 steps (Table 5.2)
  rcvl-FourRooms-15x15-radius=4: 17.24 steps (Table 5.2)
  rcvl-FourRooms-15x15-radius=5: 17.17 steps (Table 5.2)
conclusion: "with radius of 1 we get the same algorithm success rate, less complexity\
  \ and similar path optimality (\xA75.3.1)"
claims:
- says: radius 1 reaches the same success as radius 5
  metric: test_success
  a: radius=1
  b: radius=5
  expect: equal
- says: radius 1 takes fewer steps than radius 2 (Table 5.2, 16.83 vs 17.52)
  metric: test_mean_steps
  a: radius=1
  b: radius=2
  expect: less
- says: radius 1 takes fewer steps than radius 5 (Table 5.2, 16.83 vs 17.17)
  metric: test_mean_steps
  a: radius=1
  b: radius=5
  expect: less
- says: larger radii do better early in learning
  metric: eval_success
  until: 5000
  a: radius=5
  b: radius=1
  expect: greater
