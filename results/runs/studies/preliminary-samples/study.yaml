name: preliminary-samples
description: "Preliminary acquisition sample size 0 / 1k / 5k / 10k / 20k (thesis\
  \ \xA75.3.2, Table 5.3, Fig. 5.8). RCVL as the thesis otherwise (`--preset thesis`)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  preliminary.samples=0: 5
  preliminary.samples=20000: 5
preset: thesis
episodes: 25000
grid:
  agent.preliminary.samples:
  - 0
  - 1000
  - 5000
  - 10000
  - 20000
thesis:
  rcvl-FourRooms-15x15-preliminary.samples=0: final mean vicinity size 78.7 (Table
    5.3)
  rcvl-FourRooms-15x15-preliminary.samples=1000: final mean vicinity size 79.7 (Table
    5.3)
  rcvl-FourRooms-15x15-preliminary.samples=5000: final mean vicinity size 88.5 (Table
    5.3)
  rcvl-FourRooms-15x15-preliminary.samples=10000: final mean vicinity size 93.6 (Table
    5.3)
  rcvl-FourRooms-15x15-preliminary.samples=20000: final mean vicinity size 96.8 (Table
    5.3)
conclusion: "asymptotically the different setups converge to similar success rate,\
  \ although the preliminary acquisition shows its contribution in accelerating the\
  \ learning (\xA75.3.2)"
claims:
- says: acquisition accelerates learning (20k samples against none, first 5,000 episodes)
  metric: eval_success
  until: 5000
  a: preliminary.samples=20000
  b: preliminary.samples=0
  expect: greater
- says: asymptotically the setups converge to similar success
  metric: test_success
  a: preliminary.samples=20000
  b: preliminary.samples=0
  expect: equal
- says: more acquisition leaves a larger vicinity at the end (Table 5.3, 96.8 vs 78.7)
  metric: vicinity_size
  a: preliminary.samples=20000
  b: preliminary.samples=0
  expect: greater
