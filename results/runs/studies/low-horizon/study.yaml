name: low-horizon
description: "RCVL low horizon H_l (thesis \xA75.3.4, Fig. 5.10; the thesis found\
  \ 4 best). RCVL as the thesis otherwise (`--preset thesis`)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  low_horizon=4: 5
  low_horizon=6: 5
  low_horizon=8: 5
preset: thesis
episodes: 25000
grid:
  agent.low_horizon:
  - 2
  - 4
  - 6
  - 8
conclusion: "the most successful choice appears to be a horizon of 4 ... the low level\
  \ success shows a clear advantage of 4 over 6 (\xA75.3.4)"
claims:
- says: a low horizon of 4 is the most successful (against 2)
  metric: eval_success
  a: low_horizon=4
  b: low_horizon=2
  expect: greater
- says: a low horizon of 4 is the most successful (against 8)
  metric: eval_success
  a: low_horizon=4
  b: low_horizon=8
  expect: greater
- says: a horizon of 6 gives a similar success to 4
  metric: test_success
  a: low_horizon=6
  b: low_horizon=4
  expect: equal
- says: the low level's success shows a clear advantage of 4 over 6
  metric: eval_low_success
  a: low_horizon=4
  b: low_horizon=6
  expect: greater
