name: scale
description: >-
  Long horizons: RCVL, LRGP (3-D goals) and DDQN+HER in worlds beyond the thesis's
  15x15, with the defaults sized to each world (src/subgoal/experiments/sizing.py: H_h and the
  step limit from the world's longest path), 25k episodes, 3 seeds, the protocol of the main
  comparison (50 greedy evaluation episodes every 50, 1000-episode tests at 10k and 25k). FourRooms-51x51
  has its own study, scale-51 (50k episodes). RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2).
algos: [rcvl, lrgp, ddqn-her]
algo_set:
  lrgp: {agent.goal_mode: pose}
  rcvl: {agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5}
envs: [FourRooms-31x31, NineRooms-23x23, BraidMaze-21x21-s0, BraidMaze-21x21-s1, BraidMaze-21x21-s2]
seeds: 3
episodes: 25000
set: {protocol.test_at: [10000]}
