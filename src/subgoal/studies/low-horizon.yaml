name: low-horizon
description: RCVL low horizon H_l (thesis §5.3.4, Fig. 5.10; the thesis found 4 best). RCVL as the thesis otherwise (`--preset thesis`).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
preset: thesis
episodes: 25000
grid: {agent.low_horizon: [2, 4, 6, 8]}
conclusion: "the most successful choice appears to be a horizon of 4 ... the low level success shows a clear advantage of 4 over 6 (§5.3.4)"
