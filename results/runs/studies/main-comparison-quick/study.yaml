name: main-comparison-quick
description: 'The main comparison at a scale that finishes in about a quarter of an
  hour on 2 cores: FourRooms 15x15 only, 3,000 episodes, 2 seeds, a 200-episode final
  test, the same 3-D goals for every algorithm (LRGP''s 3-D variant). It shows the
  ranking early in training, not the thesis''s final figures.'
algos:
- ddqn
- ddqn-her
- lrgp
- rcvl
algo_set:
  lrgp:
    agent.goal_mode: pose
envs:
- FourRooms-15x15
seeds: 2
episodes: 3000
set:
  protocol.test_episodes: 200
