algo: ddqn-her
env: FourRooms-15x15
seed: 1
protocol:
  episodes: 3000
  eval_every: 50
  eval_episodes: 50
  test_episodes: 200
  checkpoint_every: 50
  test_at: []
  max_episode_steps: null
  torch_threads: 1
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
  epsilon:
    eps_max: 0.65
    eps_min: 0.1
    decay: 0.9994
  her:
    relabels: 1
    include_self: true
    terminal_on_success: true
  goal_mode: pose
