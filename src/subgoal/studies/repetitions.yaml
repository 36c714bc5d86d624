name: repetitions
description: Back-and-forth repetitions 1-8 in preliminary acquisition, 5,000 samples (thesis §5.3.3, Fig. 5.9).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
episodes: 25000
set: {agent.preliminary.samples: 5000}
grid: {agent.preliminary.repetitions: [1, 3, 5, 8]}
