name: symmetry
description: RCVL with unidirectional vs symmetric vicinity collection, FourRooms 15x15 (thesis §5.2.1, Figs 5.3-5.4).
algos: [rcvl]
envs: [FourRooms-15x15]
seeds: 3
episodes: 25000
grid: {agent.symmetric: [false, true]}
