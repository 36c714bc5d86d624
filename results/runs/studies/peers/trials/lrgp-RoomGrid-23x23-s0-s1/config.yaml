algo: lrgp
env: RoomGrid-23x23-s0
seed: 1
protocol:
  episodes: 25000
  eval_every: 50
  eval_episodes: 50
  test_episodes: 1000
  checkpoint_every: 50
  checkpoint_seconds: 60.0
  test_at:
  - 10000
  max_episode_steps: 249
  max_env_steps: 0
  torch_threads: 1
  update_process: false
agent:
  low:
    hidden:
    - 128
    - 128
    - 128
    - 128
    encoding: raw
    lr: 0.0003
    weight_decay: 0.01
    gamma: 1.0
    tau: 0.005
    buffer_size: 500000
    batch_size: 256
    updates_per_episode: 5
    device: cpu
  high:
    hidden:
    - 128
    - 128
    - 128
    - 128
    encoding: onehot
    lr: 0.0003
    weight_decay: 0.01
    alpha: 1.0
    gamma: 1.0
    tau: 0.005
    buffer_size: 1000000
    batch_size: 256
    updates_per_episode: 5
    policy_every: 1
    expectile: 0.5
    device: cpu
  epsilon:
    eps_max: 0.65
    eps_min: 0.1
    decay: 0.9994
  her:
    relabels: 1
    include_self: true
    terminal_on_success: true
    window: 0
  low_horizon: 4
  low_horizon_unit: forward
  high_horizon: 32
  test_budget_factor: 2
  mc_variant: thesis
  high_reward: runs
  high_step_cost: 0.0
  high_max_tuples: 0
  subgoal_match: pose
  low_learning: true
  goal_mode: pose
  shortcut: never
  retry_stuck: false
  retry_loops: false
  low_break_loops: false
  low_continuous:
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
  require_allowed: true
