name: preliminary-5k
description: >-
  Does preliminary acquisition with 5,000 samples lift RCVL's success at 5k episodes (thesis
  Fig. 5.8c)? FourRooms 15x15, 0 vs 5,000 samples, today's defaults, 5 seeds, 5,000 training
  episodes and a 1000-episode test. preliminary-quick asked the same with 2 seeds and the
  defaults of its day (exact-pose subgoals, no stack-cell exclusion). RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2). Its greedy episodes spend at most H_h proposals (agent.test_budget_factor: 1; the default is 2).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 5
episodes: 5000
set: {agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5, agent.test_budget_factor: 1}
grid: {agent.preliminary.samples: [0, 5000]}
thesis:
  rcvl-FourRooms-15x15-preliminary.samples=0: "Fig. 5.8c: below the runs with acquisition at 5k episodes"
  rcvl-FourRooms-15x15-preliminary.samples=5000: "Fig. 5.8c: above the run without acquisition at 5k episodes"
