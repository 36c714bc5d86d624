name: symmetry
description: "RCVL as the thesis (`--preset thesis`, without preliminary acquisition\
  \ as the thesis's Fig. 5.3) with unidirectional vs symmetric vicinity collection,\
  \ FourRooms 15x15 (thesis \xA75.2.1, Figs 5.3-5.4)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
seeds_per_condition:
  symmetric=False: 5
  symmetric=True: 5
preset: thesis
episodes: 25000
grid:
  agent.symmetric:
  - false
  - true
conclusion: "the symmetrical collection does not contribute to the algorithm performance\
  \ ... the default for this property is chosen to be unidirectional collection only\
  \ (\xA75.2.1)"
claims:
- says: symmetric collection does not raise success during learning (it lowers it)
  metric: eval_success
  a: symmetric=True
  b: symmetric=False
  expect: less
- says: symmetric collection proposes more subgoals
  metric: eval_subgoals
  a: symmetric=True
  b: symmetric=False
  expect: greater
