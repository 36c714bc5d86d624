name: flat-vs-round
description: Round (back and forth) vs flat preliminary acquisition, 5,000 samples (thesis §5.2.3, Fig. 5.6).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
episodes: 25000
set: {agent.preliminary.samples: 5000}
grid: {agent.preliminary.flat: [false, true]}
