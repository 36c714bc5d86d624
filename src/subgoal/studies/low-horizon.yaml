name: low-horizon
description: RCVL low horizon H_l (thesis §5.3.4, Fig. 5.10; the thesis found 4 best).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
episodes: 25000
grid: {agent.low_horizon: [2, 4, 6, 8]}
