name: thesis-row
description: >-
  Why `--preset thesis` ends below the thesis's figures: RCVL as the thesis, then the original
  code's preset, then each key on which the thesis preset follows the thesis's text rather than the
  original code switched alone to the original's value (Monte-Carlo tuples without one-run tuples;
  hindsight successes not terminal; the low level's network, 256x2 in the original code and 128x4
  in the thesis's Table A.3). The critic that scores candidates is one
  single critic in both (the original's second twin, ours the first; the twins are trained alike),
  so it has no trial of its own. FourRooms and the Empty room 15x15, 25k episodes, 3 seeds, the
  protocol of the main comparison.
algos: [rcvl]
envs: [FourRooms-15x15, Empty-15x15]
seeds: 3
preset: thesis
episodes: 25000
grid:
  - {preset: thesis}
  - {preset: original}
  - {agent.mc_variant: original}
  - {agent.her.terminal_on_success: false}
  - {agent.low.hidden: [256, 256]}
thesis:
  rcvl-FourRooms-15x15-preset=thesis: "success 0.96 at 25k (its last 10 evaluations), test 0.98 after 50k (Table 5.5)"
  rcvl-Empty-15x15-preset=thesis: "13.76 steps (Table 5.4)"
conclusion: "RCVL reaches a success of 0.96 over its last 500 evaluation episodes to episode 25,000 in FourRooms, and 0.98 in a test after 50,000; 13.76 steps in the Empty room (Tables 5.4-5.5)"
claims:  # each lever against --preset thesis, all alike: which of them closes the gap (at 25k, Table 5.5's
  # measure is the last 500 evaluation episodes; its test of 0.98 came after 50k)
  - says: the original code's preset raises FourRooms test success over --preset thesis
    metric: test_success
    a: FourRooms-15x15-preset=original
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: the original's Monte-Carlo tuples (no one-run tuples) raise FourRooms test success over --preset thesis
    metric: test_success
    a: FourRooms-15x15-mc_variant=original
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: hindsight successes that do not end the low level's run raise FourRooms test success over --preset thesis
    metric: test_success
    a: FourRooms-15x15-her.terminal_on_success=False
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: the original's 256x2 low-level network raises FourRooms test success over --preset thesis
    metric: test_success
    a: FourRooms-15x15-low.hidden=256,256
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: the original code's preset raises FourRooms' success over the last 10 evaluations to 25k (Table 5.5's 0.96) over --preset thesis
    metric: late_eval_success
    until: 25000
    a: FourRooms-15x15-preset=original
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: the original's Monte-Carlo tuples (no one-run tuples) raise FourRooms' success over the last 10 evaluations to 25k (Table 5.5's 0.96) over --preset thesis
    metric: late_eval_success
    until: 25000
    a: FourRooms-15x15-mc_variant=original
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: hindsight successes that do not end the low level's run raise FourRooms' success over the last 10 evaluations to 25k (Table 5.5's 0.96) over --preset thesis
    metric: late_eval_success
    until: 25000
    a: FourRooms-15x15-her.terminal_on_success=False
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: the original's 256x2 low-level network raises FourRooms' success over the last 10 evaluations to 25k (Table 5.5's 0.96) over --preset thesis
    metric: late_eval_success
    until: 25000
    a: FourRooms-15x15-low.hidden=256,256
    b: FourRooms-15x15-preset=thesis
    expect: greater
  - says: the original code's preset shortens the Empty room's steps per success below --preset thesis's
    metric: test_mean_steps
    a: Empty-15x15-preset=original
    b: Empty-15x15-preset=thesis
    expect: less
  - says: the original's Monte-Carlo tuples (no one-run tuples) shorten the Empty room's steps per success below --preset thesis's
    metric: test_mean_steps
    a: Empty-15x15-mc_variant=original
    b: Empty-15x15-preset=thesis
    expect: less
  - says: hindsight successes that do not end the low level's run shorten the Empty room's steps per success below --preset thesis's
    metric: test_mean_steps
    a: Empty-15x15-her.terminal_on_success=False
    b: Empty-15x15-preset=thesis
    expect: less
  - says: the original's 256x2 low-level network shortens the Empty room's steps per success below --preset thesis's
    metric: test_mean_steps
    a: Empty-15x15-low.hidden=256,256
    b: Empty-15x15-preset=thesis
    expect: less
