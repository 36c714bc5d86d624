algo: sorb
env: FourRooms-31x31
seed: 2
protocol:
  episodes: 25000
  eval_every: 50
  eval_episodes: 50
  test_episodes: 1000
  checkpoint_every: 50
  test_at:
  - 10000
  max_episode_steps: 258
  max_env_steps: 0
  torch_threads: 1
  update_process: false
agent:
  q:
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
  epsilon:
    eps_max: 0.65
    eps_min: 0.1
    decay: 0.9994
  her:
    relabels: 1
    include_self: true
    terminal_on_success: true
    window: 0
  goal_mode: pose
  max_nodes: 1000
  max_dist: 22.0
  edges: value
  waypoint_match: pose
