name: flat-vs-round
description: "Round (back and forth) vs flat preliminary acquisition, 5,000 samples\
  \ (thesis \xA75.2.3, Fig. 5.6). RCVL as the thesis otherwise (`--preset thesis`)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  preliminary.flat=False: 5
  preliminary.flat=True: 5
preset: thesis
episodes: 25000
set:
  agent.preliminary.samples: 5000
grid:
  agent.preliminary.flat:
  - false
  - true
conclusion: "the suggested back and forth technique contributes to the performance\
  \ ... eventually this gap is closed and both ways converge to similar success rates\
  \ (\xA75.2.3)"
claims:
- says: round (back and forth) acquisition contributes to performance early
  metric: eval_success
  until: 5000
  a: preliminary.flat=False
  b: preliminary.flat=True
  expect: greater
- says: round acquisition gives the low level a higher success from the start
  metric: eval_low_success
  until: 5000
  a: preliminary.flat=False
  b: preliminary.flat=True
  expect: greater
- says: eventually both converge to similar success
  metric: test_success
  a: preliminary.flat=False
  b: preliminary.flat=True
  expect: equal
