name: main-comparison
description: >-
  The thesis's comparison (§5.4, Tables 5.4 and 5.5): DDQN, DDQN+HER, LRGP and RCVL in the
  Empty room and FourRooms 15x15, 25k episodes each, 5 seeds for RCVL and 3 for the rest, with
  the thesis protocol (50 greedy evaluation episodes every 50, a 1000-episode final test).
  Every algorithm gets the same task, 3-D (pose) goals: LRGP runs its 3-D variant here (its
  original 2-D goals are an easier task). RCRL's own study is rcrl.yaml: its successes use
  manual positioning and are not comparable. RCVL decides as the thesis does (no shortcuts
  through the goal stack, stack cells allowed, a stuck greedy run fails, the best candidate by
  Q): the archived trials ran before those options existed; RCVL with them is the study
  rcvl-improved. RCVL learns at Tables A.3-A.4's 3e-4 on both levels (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original code's five critic steps an episode (agent.high.updates_per_episode; the default is 2). RCVL's and LRGP's greedy episodes spend at most H_h proposals (agent.test_budget_factor: 1; the default is 2).
algos: [ddqn, ddqn-her, lrgp, rcvl]
algo_set:
  lrgp: {agent.goal_mode: pose, agent.test_budget_factor: 1}
  rcvl: {agent.shortcut: never, agent.exclude_stack: false, agent.retry_stuck: false, agent.step_tiebreak: never,
         agent.low.lr: 0.0003, agent.high.lr: 0.0003, agent.high.updates_per_episode: 5, agent.test_budget_factor: 1}
envs: [Empty-15x15, FourRooms-15x15]
seeds: 3
seeds_per_algo: {rcvl: 5}
episodes: 25000
thesis:
  ddqn-FourRooms-15x15: "success 0.10 at 25k, 0.22 at 50k, test 0.23 (Table 5.5)"
  ddqn-her-FourRooms-15x15: "success 0.22 at 25k, 0.44 at 50k, test 0.44 (Table 5.5)"
  lrgp-FourRooms-15x15: "success 0.72 at 25k, 0.80 at 50k, test 0.85 (Table 5.5)"
  rcvl-FourRooms-15x15: "success 0.96 at 25k, 0.97 at 50k, test 0.98 (Table 5.5)"
  ddqn-Empty-15x15: "12.72 steps (Table 5.4)"
  ddqn-her-Empty-15x15: "12.86 steps (Table 5.4)"
  lrgp-Empty-15x15: "17.04 steps (Table 5.4)"
  rcvl-Empty-15x15: "13.76 steps (Table 5.4)"
