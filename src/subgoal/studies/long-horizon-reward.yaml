name: long-horizon-reward
description: >-
  The high level's cost at FourRooms-31x31, RCVL with the defaults sized to the world, 10k
  episodes, 3 seeds: counted in low runs (`agent.high_reward: runs`, the thesis) or in primitive
  steps (`steps`). On the 25k checkpoints of the `scale` study, 97% of the excess over the optimum
  is the high level's choice of waypoints (benchmarks/path_excess.py: plan / optimal 1.082, steps /
  plan 1.003), which a cost in runs does not see within a run's four steps. The `runs` arm is the
  `scale` study's 31x31 trials, tested at 10k (adopt them: `--adopt` with their directories). RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2).
algos: [rcvl]
envs: [FourRooms-31x31]
seeds: 3
episodes: 10000
set: {agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5}
grid: {agent.high_reward: [runs, steps]}
claims:
  - says: "our hypothesis, not the thesis's: a cost in steps shortens the path"
    metric: test_steps_over_optimal
    a: high_reward=steps
    b: high_reward=runs
    expect: less
  - says: "and keeps the success"
    metric: test_success
    a: high_reward=steps
    b: high_reward=runs
    expect: equal
