name: main-comparison-quick
description: 'The main comparison at a scale that finishes in about a quarter of an
  hour on 2 cores: FourRooms 15x15 only, 2,000 episodes, 2 seeds, a 200-episode final
  test. It shows the ranking early in training, not the thesis''s final figures. RCVL''s
  and LRGP''s greedy episodes spend at most H_h proposals (agent.test_budget_factor:
  1; the default is 2).'
algos:
- ddqn
- ddqn-her
- lrgp
- rcvl
algo_set:
  rcvl:
    agent.test_budget_factor: 1
  lrgp:
    agent.test_budget_factor: 1
envs:
- FourRooms-15x15
seeds: 2
episodes: 2000
set:
  protocol.test_episodes: 200
