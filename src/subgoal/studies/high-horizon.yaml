name: high-horizon
description: RCVL high horizon H_h, the most proposals per episode (thesis §5.3.5, Fig. 5.11; 5 and 8 too low).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
episodes: 25000
grid: {agent.high_horizon: [5, 8, 10, 15]}
