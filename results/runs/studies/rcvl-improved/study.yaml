name: rcvl-improved
description: "RCVL with today's defaults \u2014 candidates on goal-stack cells left\
  \ out (agent.exclude_stack), shortcuts through the goal stack and retries of stuck\
  \ greedy runs at test time (agent.shortcut: test, agent.retry_stuck) \u2014 FourRooms\
  \ 15x15, 25k episodes, 5 seeds, the protocol of the main comparison (50 greedy evaluation\
  \ episodes every 50, a 1000-episode test). Its trials differ from the main comparison's\
  \ RCVL trials only in those three options."
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 5
episodes: 25000
thesis:
  rcvl-FourRooms-15x15: success 0.96 at 25k, 0.97 at 50k, test 0.98 (Table 5.5)
