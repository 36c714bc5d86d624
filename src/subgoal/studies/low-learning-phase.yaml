name: low-learning-phase
description: >-
  When the low level learns, with 5,000 preliminary samples (thesis §5.2.2, Table 5.1, Fig. 5.5):
  during acquisition only, during concurrent learning only, or both.
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
episodes: 25000
set: {agent.preliminary.samples: 5000}
grid:
  - {agent.preliminary.low_learning: true, agent.low_learning: false}
  - {agent.preliminary.low_learning: false, agent.low_learning: true}
  - {agent.preliminary.low_learning: true, agent.low_learning: true}
