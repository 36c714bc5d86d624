name: scale-51
description: >-
  Long horizons in FourRooms-51x51: RCVL, LRGP (3-D goals) and DDQN+HER with the
  defaults sized to the world (H_h 54, the step limit 429), 50k episodes with a 1000-episode
  test at 25k as well (test-ep25000.json), 3 seeds. RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2).
algos: [rcvl, lrgp, ddqn-her]
algo_set:
  lrgp: {agent.goal_mode: pose}
  rcvl: {agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5}
envs: [FourRooms-51x51]
seeds: 3
episodes: 50000
set: {protocol.test_at: [25000]}
