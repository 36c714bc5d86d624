name: high-horizon
description: "RCVL as the thesis (`--preset thesis`) with the high horizon H_h, the\
  \ most proposals per episode, at 5, 8, 15 and 20 (thesis \xA75.3.5, Fig. 5.11)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  high_horizon=15: 5
  high_horizon=20: 5
preset: thesis
episodes: 25000
grid:
  agent.high_horizon:
  - 5
  - 8
  - 15
  - 20
conclusion: "horizon of 5 is too low ... 8 also seems suboptimal ... 15 and 20 behave\
  \ very similar ... a good choice for the high horizon would be then 15 (\xA75.3.5)"
claims:
- says: a high horizon of 5 is too low (against 15)
  metric: test_success
  a: high_horizon=5
  b: high_horizon=15
  expect: less
- says: a high horizon of 8 is suboptimal (against 15)
  metric: test_success
  a: high_horizon=8
  b: high_horizon=15
  expect: less
- says: 15 and 20 behave very similarly
  metric: test_success
  a: high_horizon=20
  b: high_horizon=15
  expect: equal
