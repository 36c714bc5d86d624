name: continuous
description: 'Continuous navigation: RCVL and LRGP seeing MuJoCo''s PointMaze through
  its cells, against flat SAC+HER, on the Medium and Large mazes of Gymnasium-Robotics,
  3 seeds, every run given the same 200,000 environment steps (training ends at the
  first evaluation past them), 50 greedy evaluation episodes every 50, a 1000-episode
  test; the step limits are the mazes'' registered ones. Stable-Baselines3''s SAC
  with HER is the external reference at the same steps (benchmarks/sb3_point_maze.py).
  RCVL''s and LRGP''s greedy episodes spend at most H_h proposals (agent.test_budget_factor:
  1; the default is 2).'
algos:
- rcvl
- lrgp
- sac-her
algo_set:
  rcvl:
    agent.test_budget_factor: 1
  lrgp:
    agent.test_budget_factor: 1
envs:
- PointMaze_Medium-v3
- PointMaze_Large-v3
seeds: 3
episodes: 100000
set:
  protocol.max_env_steps: 200000
