algo: sac-her
env: PointMaze_Large-v3
seed: 2
protocol:
  episodes: 100000
  eval_every: 50
  eval_episodes: 50
  test_episodes: 1000
  checkpoint_every: 50
  checkpoint_seconds: 60.0
  test_at: []
  max_episode_steps: null
  max_env_steps: 200000
  torch_threads: 1
  update_process: false
agent:
  sac:
    hidden:
    - 256
    - 256
    lr: 0.0003
    gamma: 0.99
    tau: 0.005
    buffer_size: 1000000
    batch_size: 256
    updates_per_step: 1.0
    learning_starts: 1000
    init_alpha: 1.0
    target_entropy_scale: 1.0
  her:
    relabels: 4
    include_self: true
    terminal_on_success: true
    window: 0
