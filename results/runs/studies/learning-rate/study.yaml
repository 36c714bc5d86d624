name: learning-rate
description: 'RCVL with both levels'' learning rate at 1e-3 (agent.low.lr and agent.high.lr,
  3e-4 in Tables A.3-A.4), the candidate that halved the episodes to a 0.97 evaluation
  on FourRooms-15x15 (benchmarks/episodes_to_bar.py, validation seeds 10 and 11),
  checked unchanged on three other worlds before it became RCVL''s default on grids:
  Empty-15x15, FourRooms-31x31 and NineRooms-23x23 (their sized defaults), the same
  validation seeds, which no reported row uses, 25k episodes, the protocol of the
  main comparison. Judged against the seed spread of the same defaults learning at
  3e-4 on those worlds. Its high level takes the original code''s five critic steps
  an episode (agent.high.updates_per_episode; the default is 2, checked by the study
  high-updates). In Empty-15x15 greedy episodes spend at most H_h proposals (agent.test_budget_factor:
  1; the default, and the size rule''s value in the two longer worlds, is 2).'
algos:
- rcvl
envs:
- Empty-15x15
- FourRooms-31x31
- NineRooms-23x23
env_set:
  Empty-15x15:
    rcvl:
      agent.test_budget_factor: 1
seeds:
- 10
- 11
episodes: 25000
set:
  agent.low.lr: 0.001
  agent.high.lr: 0.001
  agent.high.updates_per_episode: 5
