name: rcrl
description: "RCRL as Algorithm 3 and with the levelled repair of \xA76.1.2, Empty\
  \ room and FourRooms 15x15, 25k episodes, 3 seeds (thesis \xA75.4.1: about 0.5 success\
  \ in the Empty room). Successes use manual positioning of the agent, so they are\
  \ not comparable with the other algorithms'. Its greedy episodes spend at most H_h\
  \ proposals (agent.test_budget_factor: 1; the default is 2)."
algos:
- rcrl
envs:
- Empty-15x15
- FourRooms-15x15
seeds: 3
episodes: 25000
grid:
  agent.levelled:
  - false
  - true
thesis:
  rcrl-Empty-15x15-levelled=False: "about 0.5 success (\xA75.4.1)"
set:
  agent.test_budget_factor: 1
