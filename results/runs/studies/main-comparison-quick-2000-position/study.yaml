name: main-comparison-quick
description: 'The main comparison at a scale that finishes in about a quarter of an
  hour on 2 cores: FourRooms 15x15 only, 2,000 episodes, 2 seeds, a 200-episode final
  test. It shows the ranking early in training, not the thesis''s final figures.'
algos:
- ddqn
- ddqn-her
- lrgp
- rcvl
envs:
- FourRooms-15x15
seeds: 2
episodes: 2000
set:
  protocol.test_episodes: 200
