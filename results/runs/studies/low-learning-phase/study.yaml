name: low-learning-phase
description: "When the low level learns, with 5,000 preliminary samples (thesis \xA7\
  5.2.2, Table 5.1, Fig. 5.5): during acquisition only, during concurrent learning\
  \ only, or both. RCVL as the thesis otherwise (`--preset thesis`)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  preliminary.low_learning=False-low_learning=True: 5
  preliminary.low_learning=True-low_learning=False: 5
  preliminary.low_learning=True-low_learning=True: 5
preset: thesis
episodes: 25000
set:
  agent.preliminary.samples: 5000
grid:
- agent.preliminary.low_learning: true
  agent.low_learning: false
- agent.preliminary.low_learning: false
  agent.low_learning: true
- agent.preliminary.low_learning: true
  agent.low_learning: true
conclusion: "the learning of the low level should be integrated during preliminary\
  \ acquisition, if done, and always during the concurrent learning with the high\
  \ level (\xA75.2.2)"
claims:
- says: learning the low level during acquisition too contributes a bit
  metric: eval_success
  a: preliminary.low_learning=True-low_learning=True
  b: preliminary.low_learning=False-low_learning=True
  expect: greater
- says: skipping concurrent learning is the worst
  metric: eval_success
  a: preliminary.low_learning=True-low_learning=False
  b: preliminary.low_learning=False-low_learning=True
  expect: less
- says: skipping concurrent learning proposes more subgoals
  metric: eval_subgoals
  a: preliminary.low_learning=True-low_learning=False
  b: preliminary.low_learning=True-low_learning=True
  expect: greater
