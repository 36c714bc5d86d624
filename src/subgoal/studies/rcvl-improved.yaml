name: rcvl-improved
description: >-
  RCVL with today's defaults — candidates on goal-stack cells left out (agent.exclude_stack),
  and at test time shortcuts through the goal stack, retries of stuck greedy runs and the
  low level's step estimates among near-best candidates (agent.shortcut: test,
  agent.retry_stuck, agent.step_tiebreak: test) — in FourRooms and the Empty room 15x15, 25k
  episodes, 5 seeds, the protocol of the main comparison (50 greedy evaluation episodes every
  50, a 1000-episode test). Its trials differ from the main comparison's RCVL trials only in
  those four options. The FourRooms trials ran before agent.step_tiebreak existed: their
  test.json is without it, test-step-tiebreak.json with it. RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2). Its greedy episodes spend at most H_h proposals (agent.test_budget_factor: 1; the default is 2).
algos: [rcvl]
envs: [FourRooms-15x15, Empty-15x15]
seeds: 5
episodes: 25000
set: {agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5, agent.test_budget_factor: 1}
thesis:
  rcvl-FourRooms-15x15: "success 0.96 at 25k, 0.97 at 50k, test 0.98 (Table 5.5)"
  rcvl-Empty-15x15: "13.76 steps (Table 5.4)"
