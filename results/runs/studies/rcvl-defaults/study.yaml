name: rcvl-defaults
description: 'RCVL with today''s defaults on grids, both levels learning at 1e-3 and
  the high level taking two critic steps an episode, in FourRooms and the Empty room
  15x15, 25k episodes, 5 seeds, the protocol of the main comparison (50 greedy evaluation
  episodes every 50, a 1000-episode test). Its trials differ from rcvl-improved''s
  only in those two: 3e-4 there (Tables A.3-A.4), and five critic steps (the original
  code''s). Its greedy episodes spend at most H_h proposals (agent.test_budget_factor:
  1; the default is 2); test-budget2.json is each trial''s final test with 2.'
algos:
- rcvl
envs:
- FourRooms-15x15
- Empty-15x15
seeds: 5
episodes: 25000
thesis:
  rcvl-FourRooms-15x15: success 0.96 at 25k, 0.97 at 50k, test 0.98 (Table 5.5)
  rcvl-Empty-15x15: 13.76 steps (Table 5.4)
set:
  agent.test_budget_factor: 1
