name: value-estimation
description: "RCVL with the value-estimation targets of \xA74.5.4 (a tuple's target\
  \ is the critic's Q where it rates the detour above V) against the Monte-Carlo targets,\
  \ FourRooms 15x15, 3,000 episodes, 2 seeds, 200-episode test. The thesis reports\
  \ that the variant did not learn. (In the archived run the Monte-Carlo trials are\
  \ the subgoal-match study's cell trials, the same configuration and seeds.) RCVL\
  \ learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the\
  \ default is 1e-3), its high level taking the original code's five critic steps\
  \ an episode (agent.high.updates_per_episode; the default is 2). Its greedy episodes\
  \ spend at most H_h proposals (agent.test_budget_factor: 1; the default is 2)."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 2
episodes: 3000
set:
  protocol.test_episodes: 200
  agent.low.lr: 0.0003
  agent.high.lr: 0.0003
  agent.high.updates_per_episode: 5
  agent.test_budget_factor: 1
grid:
  agent.value_estimation:
  - false
  - true
