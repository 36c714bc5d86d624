name: main-comparison-quick
description: >-
  The main comparison at a scale that finishes in about a quarter of an hour on 2 cores:
  FourRooms 15x15 only, 3,000 episodes, 2 seeds, a 200-episode final test, the same 3-D goals
  for every algorithm (LRGP's 3-D variant). It shows the ranking early in training, not the
  thesis's final figures. RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2). RCVL's and LRGP's greedy episodes spend at most H_h proposals (agent.test_budget_factor: 1; the default is 2).
algos: [ddqn, ddqn-her, lrgp, rcvl]
algo_set:
  lrgp: {agent.goal_mode: pose, agent.test_budget_factor: 1}
  rcvl: {agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5, agent.test_budget_factor: 1}
envs: [FourRooms-15x15]
seeds: 2
episodes: 3000
set: {protocol.test_episodes: 200}
