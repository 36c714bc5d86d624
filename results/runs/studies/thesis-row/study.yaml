name: thesis-row
description: 'Why `--preset thesis` ends below the thesis''s figures: RCVL as the
  thesis, then the original code''s preset, then each key on which the thesis preset
  follows the thesis''s text rather than the original code switched alone to the original''s
  value (Monte-Carlo tuples without one-run tuples; hindsight successes not terminal;
  the low level''s network, 256x2 in the original code and 128x4 in the thesis''s
  Table A.3). The critic that scores candidates is one single critic in both (the
  original''s second twin, ours the first; the twins are trained alike), so it has
  no trial of its own. FourRooms and the Empty room 15x15, 25k episodes, 3 seeds,
  the protocol of the main comparison.'
algos:
- rcvl
envs:
- FourRooms-15x15
- Empty-15x15
seeds: 3
preset: thesis
episodes: 25000
grid:
- preset: thesis
- preset: original
- agent.mc_variant: original
- agent.her.terminal_on_success: false
- agent.low.hidden:
  - 256
  - 256
thesis:
  rcvl-FourRooms-15x15-preset=thesis: success 0.96 at 25k, test 0.98 (Table 5.5)
  rcvl-Empty-15x15-preset=thesis: 13.76 steps (Table 5.4)
conclusion: RCVL reaches a test success of 0.98 in FourRooms and 13.76 steps in the
  Empty room (Tables 5.4-5.5)
