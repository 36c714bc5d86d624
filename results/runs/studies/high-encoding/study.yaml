name: high-encoding
description: 'The high level''s input encoding (docs/fidelity.md, "Input encoding"):
  raw integers (x, y, dir), as the original code everywhere, against scaled x, y with
  a one-hot direction, the default of every hierarchical run before the thesis preset
  was corrected. RCVL as the thesis otherwise (`--preset thesis`), FourRooms 15x15,
  25k episodes, 3 seeds, 1000-episode tests.'
algos:
- rcvl
envs:
- FourRooms-15x15
seeds: 3
preset: thesis
episodes: 25000
grid:
  agent.high.encoding:
  - raw
  - onehot
