name: repetitions
description: "Back-and-forth repetitions 1-8 in preliminary acquisition, 5,000 samples\
  \ (thesis \xA75.3.3, Fig. 5.9). RCVL as the thesis otherwise (`--preset thesis`)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  preliminary.repetitions=1: 5
  preliminary.repetitions=5: 5
  preliminary.repetitions=8: 5
preset: thesis
episodes: 25000
set:
  agent.preliminary.samples: 5000
grid:
  agent.preliminary.repetitions:
  - 1
  - 3
  - 5
  - 8
conclusion: "5 repetition contributed a bit, while 8 repetition results with similar\
  \ success rate ... stay with 5 repetitions (\xA75.3.3)"
claims:
- says: 5 repetitions contribute a bit over 1
  metric: eval_success
  a: preliminary.repetitions=5
  b: preliminary.repetitions=1
  expect: greater
- says: 8 repetitions give a similar success to 5
  metric: test_success
  a: preliminary.repetitions=8
  b: preliminary.repetitions=5
  expect: equal
- says: with 1 repetition the low level starts lower (first 5,000 episodes, against
    5)
  metric: eval_low_success
  until: 5000
  a: preliminary.repetitions=1
  b: preliminary.repetitions=5
  expect: less
