name: high-updates
description: >-
  RCVL with its high level taking two critic gradient steps after every episode instead of five
  (agent.high.updates_per_episode; the original code's n_updates is 5, the thesis gives no number),
  the candidate that took RCVL on FourRooms-15x15 to a 0.97 evaluation in as many episodes at
  less than half the high level's work (benchmarks/episodes_to_bar.py, validation seeds 10-13),
  checked unchanged on three other worlds: Empty-15x15, FourRooms-31x31 and NineRooms-23x23 (their
  sized defaults), validation seeds 10 and 11, which no reported row uses, 25k episodes, the
  protocol of the main comparison. Judged against the same defaults with five steps on those
  worlds and seeds (the study learning-rate). In Empty-15x15 greedy episodes spend at most H_h proposals (agent.test_budget_factor: 1; the default, and the size rule's value in the two longer worlds, is 2).
algos: [rcvl]
envs: [Empty-15x15, FourRooms-31x31, NineRooms-23x23]
env_set:
  Empty-15x15: {rcvl: {agent.test_budget_factor: 1}}
seeds: [10, 11]
episodes: 25000
set: {agent.high.updates_per_episode: 2}
