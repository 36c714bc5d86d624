name: peers
description: 'RCVL beside the peers a researcher would compare it with, on the same
  harness: SoRB (search on the replay buffer over the flat DDQN+HER''s own values),
  tabular HierQ with 2 and 3 levels, LRGP (3-D goals) and DDQN+HER, in FourRooms 15x15
  and the long-horizon worlds, defaults sized to each world, 25k episodes, 3 seeds,
  one step limit and protocol for every row (50 greedy evaluation episodes every 50,
  1000-episode tests at 10k and 25k). HierQ''s goals are cells (as LRGP''s original);
  the others'' are poses. HierQ checkpoints every 5,000 episodes: its tables are hundreds
  of megabytes in the larger worlds. Beside the worlds the options were chosen on,
  three no option was chosen on: FourRooms 15x15 slipping a quarter of its actions,
  one Spiral and one RoomGrid. LRGP''s trials also sweep the general options of the
  goal-stack hierarchies after training, and the report adds LRGP with the combination
  chosen on validation draws. RCVL learns at Tables A.3-A.4''s 3e-4 on both levels
  (agent.low.lr, agent.high.lr; the default is 1e-3), its high level taking the original
  code''s five critic steps an episode (agent.high.updates_per_episode; the default
  is 2). In FourRooms 15x15 and its slipping variant RCVL''s and LRGP''s greedy episodes
  spend at most H_h proposals (agent.test_budget_factor: 1; the default, and the size
  rule''s value in the longer worlds, is 2). SoRB''s trials are also tested with exact
  shortest steps as the graph''s edge weights (agent.edges: oracle, test-edges=oracle.json):
  an upper bound for any planner over the same nodes and low level, which says how
  much of SoRB''s shortfall is its value estimates'' and how much its low level''s
  walking.'
algos:
- rcvl
- lrgp
- sorb
- hierq
- hierq@three-levels
- ddqn-her
algo_set:
  lrgp:
    agent.goal_mode: pose
  hierq:
    protocol.checkpoint_every: 5000
  rcvl:
    agent.low.lr: 0.0003
    agent.high.lr: 0.0003
    agent.high.updates_per_episode: 5
envs:
- FourRooms-15x15
- FourRooms-31x31
- NineRooms-23x23
- BraidMaze-21x21-s0
- BraidMaze-21x21-s1
- BraidMaze-21x21-s2
- FourRooms-15x15-slip25
- Spiral-21x21
- RoomGrid-23x23-s0
env_set:
  FourRooms-15x15:
    rcvl:
      agent.test_budget_factor: 1
    lrgp:
      agent.test_budget_factor: 1
  FourRooms-15x15-slip25:
    rcvl:
      agent.test_budget_factor: 1
    lrgp:
      agent.test_budget_factor: 1
seeds: 3
episodes: 25000
set:
  protocol.test_at:
  - 10000
choose:
  lrgp:
    agent.test_budget_factor:
    - 1
    - 2
    agent.shortcut:
    - never
    - test
    agent.retry_stuck:
    - false
    - true
    agent.retry_loops:
    - false
    - true
    agent.low_break_loops:
    - false
    - true
also_test:
  sorb:
    agent.edges: oracle
