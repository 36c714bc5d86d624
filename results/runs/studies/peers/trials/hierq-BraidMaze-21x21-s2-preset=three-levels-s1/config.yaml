algo: hierq
env: BraidMaze-21x21-s2
seed: 1
protocol:
  episodes: 25000
  eval_every: 50
  eval_episodes: 50
  test_episodes: 1000
  checkpoint_every: 5000
  test_at:
  - 10000
  max_episode_steps: 326
  max_env_steps: 0
  torch_threads: 1
  update_process: false
agent:
  levels: 3
  horizon: null
  alpha: 0.5
  gamma: 1.0
  subgoal_test_rate: 0.3
  relabels: 8
  buffer_size: 1000000
  batch_size: 256
  updates_per_episode: 10
  epsilon:
    eps_max: 0.65
    eps_min: 0.1
    decay: 0.9994
  goal_mode: position
