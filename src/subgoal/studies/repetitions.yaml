name: repetitions
description: Back-and-forth repetitions 1-8 in preliminary acquisition, 5,000 samples (thesis §5.3.3, Fig. 5.9). RCVL as the thesis otherwise (`--preset thesis`).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
preset: thesis
episodes: 25000
set: {agent.preliminary.samples: 5000}
grid: {agent.preliminary.repetitions: [1, 3, 5, 8]}
conclusion: "5 repetition contributed a bit, while 8 repetition results with similar success rate ... stay with 5 repetitions (§5.3.3)"
