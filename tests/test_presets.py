"""``--preset thesis`` and ``--preset original``, key by key, against their sources.

Each table below is the whole resolved configuration of a preset (every key, nothing left out),
each value beside the passage it comes from: the thesis (docs/reference/thesis.md: "T") or
the original code (docs/reference/original-code.md: "OC"). Where the thesis is silent the
thesis preset takes the original's choice and says so. A key added to a config without a line
here fails the test, so a preset can never drift from its source unnoticed.
"""

from __future__ import annotations

import pytest

from subgoal.experiments.config import to_dict
from subgoal.experiments.setup import resolve_config

PROTOCOL = {
    "protocol.episodes": 50_000,  # T Figs 5.3-5.16 plot 50,000 episodes
    "protocol.eval_every": 50,  # OC test_each 50 (T §5: a success rate every 50 episodes)
    "protocol.eval_episodes": 50,  # OC n_episodes_test 50
    "protocol.test_episodes": 1000,  # T Tables 5.2, 5.4, 5.5: 1,000 test episodes
    "protocol.checkpoint_every": 50,  # ours: no effect on a run
    "protocol.checkpoint_seconds": 60.0,  # ours: no effect on a run
    "protocol.test_at": [],  # ours: no effect on a run
    "protocol.max_episode_steps": None,  # T silent; OC the env's 4 (w + h) = 120
    "protocol.max_env_steps": 0,  # T counts episodes, no budget of environment steps
    "protocol.torch_threads": 1,  # ours: no effect on a run
    "protocol.update_process": False,  # ours: no effect on a run
}

DDQN_THESIS = {  # T Table A.3
    "hidden": [128, 128, 128, 128],  # T Table A.3
    "encoding": "raw",  # T silent; OC §2.1 raw integers, "no one-hot encoding anywhere"
    "lr": 3e-4,  # T Table A.3
    "weight_decay": 0.01,  # T Table A.3 "AdamW (default)"
    "gamma": 1.0,  # T Table A.3
    "tau": 0.005,  # T Table A.3
    "buffer_size": 500_000,  # T Table A.3
    "batch_size": 256,  # T Table A.2
    "updates_per_episode": 5,  # T silent ("every n episodes: update networks"); OC n_updates 5
    "device": "cpu",  # ours: where the maths runs, not what it is
}
DDQN_ORIGINAL = {**DDQN_THESIS, "hidden": [256, 256]}  # OC §2.0: the callers pass (256, 256)

SAC_THESIS = {  # T Table A.4
    "hidden": [128, 128, 128, 128],  # T Table A.4
    "encoding": "raw",  # T silent; OC §2.1 raw integers
    "lr": 3e-4,  # T Table A.4
    "weight_decay": 0.01,  # T Table A.4 "AdamW (default)"
    "alpha": 1.0,  # T Table A.4
    "gamma": 1.0,  # T Table A.4
    "tau": 0.005,  # T Table A.4
    "buffer_size": 1_000_000,  # T Table A.4
    "batch_size": 256,  # T Table A.2
    "updates_per_episode": 5,  # T silent (Alg. 4 l. 38); OC high.update(n_updates = 5)
    "policy_every": 1,  # T silent; OC every SAC step updates critics, V and actor
    "expectile": 0.5,  # T §2.6.3.1 the critics' mean squared error; OC mse_loss
    "device": "cpu",  # ours: where the maths runs, not what it is
}

EPSILON = {  # T Table A.3 "decay 0.65 to 0.1"; OC §2.0 the exact schedule
    "epsilon.eps_max": 0.65,
    "epsilon.eps_min": 0.1,
    "epsilon.decay": 0.9994,
}

HER_THESIS = {
    "her.relabels": 1,  # T §3.2 'future'; OC k = 1
    "her.include_self": True,  # T silent; OC the future index drawn from [i, T-1]
    # T Alg. 4 l. 22-27: a transition that reaches its goal ends the sub-task (done = achieved);
    # OC kept a relabelled success's old flag, a bug (docs/fidelity.md, "HER terminal flag")
    "her.terminal_on_success": True,
    "her.window": 0,  # T §3.2 any future state of the episode; OC the same
}
HER_ORIGINAL = {**HER_THESIS, "her.terminal_on_success": False}  # OC §2.0 HER


def nested(prefix: str, table: dict) -> dict:
    return {f"{prefix}{k}": v for k, v in table.items()}


# The low level of the continuous worlds (Haarnoja et al. 2018); no key of it acts on a grid world.
CONTINUOUS_LOW = {
    "hidden": [256, 256],
    "lr": 3e-4,
    "gamma": 0.99,
    "tau": 0.005,
    "buffer_size": 1_000_000,
    "batch_size": 256,
    "updates_per_step": 1.0,
    "learning_starts": 1000,
    "init_alpha": 1.0,
    "target_entropy_scale": 1.0,
}

HIERARCHY_THESIS = {
    **nested("agent.low.", DDQN_THESIS),
    **nested("agent.low_continuous.", CONTINUOUS_LOW),
    **nested("agent.high.", SAC_THESIS),
    **nested("agent.", EPSILON),
    **nested("agent.", HER_THESIS),
    "agent.low_horizon": 4,  # T Tables A.1, A.2
    # T Alg. 4 l. 19 counts "low steps"; the thesis's H_l = 4 was measured with the original code,
    # where it bounds forward moves (OC §2.0): the unit of every figure it reports (docs/fidelity.md, "Low horizon")
    "agent.low_horizon_unit": "forward",
    "agent.high_horizon": 15,  # T Tables A.1, A.2
    "agent.test_budget_factor": 1,  # T Alg. 4 l. 12, Alg. 3 l. 9: H_h bounds every episode, tests too
    "agent.mc_variant": "thesis",  # T §4.3.3's worked example, one-run tuples included
    "agent.high_reward": "runs",  # T §4.3.3: minus the number of subgoals
    "agent.high_step_cost": 0.0,  # T §4.3.3: the steps inside a run cost nothing
    "agent.high_max_tuples": 0,  # T §4.3.3: every tuple of the chain
    "agent.subgoal_match": "pose",  # T Alg. 4 l. 22, Alg. 3 l. 20: achieved = (s' == g)
    "agent.low_learning": True,  # T §5.2.2: the low level learns throughout
    "agent.shortcut": "never",  # T Alg. 4 l. 9: the decision targets the stack's top
    "agent.retry_stuck": False,  # T silent; OC a stuck greedy run fails the test episode
    "agent.retry_loops": False,  # T silent; OC a greedy run back onto a visited state is not noticed
    "agent.low_break_loops": False,  # T Alg. 4 l. 20: the greedy action, wherever the run has been before
}
HIERARCHY_ORIGINAL = {
    **HIERARCHY_THESIS,
    **nested("agent.low.", DDQN_ORIGINAL),
    **nested("agent.", HER_ORIGINAL),
    "agent.mc_variant": "original",  # OC §2.1 high MC tuples: goals at least two runs away
}

RCVL_THESIS = {
    **HIERARCHY_THESIS,
    "agent.goal_mode": "pose",  # T §4.5: 3-D subgoals and goals
    "agent.radius": 1,  # T Table A.2
    "agent.symmetric": False,  # T Table A.2
    "agent.candidate_q": "q1",  # T Alg. 6 "Q_value(s, a, g)", one critic; OC q_2 alone (T says neither min nor mean)
    "agent.exclude_current_cell": False,  # T §4.5.2: such a proposal is illegal and penalised, not skipped
    "agent.exclude_stack": False,  # T Alg. 6: every vicinity state is a candidate
    "agent.step_tiebreak": "never",  # T Alg. 6: the argmax of Q
    "agent.step_tiebreak_margin": 1.0,  # inert with step_tiebreak never
    "agent.step_estimate": "low",  # inert with step_tiebreak never
    "agent.memory_search": "never",  # T Alg. 6: the critic ranks every candidate
    "agent.value_estimation": False,  # T §4.5.4: Monte-Carlo returns are the method, the variant an ablation
    "agent.preliminary.samples": 0,  # T Table A.2
    "agent.preliminary.repetitions": 5,  # T Table A.2
    "agent.preliminary.flat": False,  # T Table A.2: round
    "agent.preliminary.low_learning": True,  # T §5.2.2
    "agent.preliminary.low_updates": 3,  # T silent; OC §2.1 preliminary acquisition: 3 per sample
}
RCVL_ORIGINAL = {**RCVL_THESIS, **HIERARCHY_ORIGINAL}

LRGP_THESIS = {
    **HIERARCHY_THESIS,
    "agent.goal_mode": "position",  # T silent on LRGP's goals; OC §2.2 2-D goals (docs/fidelity.md, "LRGP goals")
    "agent.require_allowed": True,  # T §4.2 via [30]; OC §2.2 the is_allowed filter
}
LRGP_ORIGINAL = {**LRGP_THESIS, **HIERARCHY_ORIGINAL}

RCRL_THESIS = {
    **HIERARCHY_THESIS,
    "agent.goal_mode": "pose",  # T §4.4: 3-D starting states
    "agent.levelled": False,  # T Alg. 3: one accumulation (§6.1.2's repair is --preset levelled)
    "agent.max_resample": 10,  # T silent; OC resampled without bound (ours: bounded; fidelity, "RCRL resampling")
    "agent.require_allowed": True,  # T silent; OC §2.3 an allowed (visited) state is required
}
RCRL_ORIGINAL = {**RCRL_THESIS, **HIERARCHY_ORIGINAL}

FLAT_THESIS = {
    **nested("agent.q.", DDQN_THESIS),
    **nested("agent.", EPSILON),
    **nested("agent.", HER_THESIS),
    "agent.goal_mode": "pose",  # T §5.1.1: goals (x, y, dir)
}
FLAT_ORIGINAL = {**FLAT_THESIS, **nested("agent.q.", DDQN_ORIGINAL), **nested("agent.", HER_ORIGINAL)}
NO_HER = {"agent.her.relabels": 0}  # plain DDQN

ORIGINAL_PROTOCOL = {**PROTOCOL, "protocol.episodes": 25_000}  # OC n_episodes 25000

EXPECTED = {
    ("rcvl", "thesis"): {**PROTOCOL, **RCVL_THESIS},
    ("rcvl", "original"): {**ORIGINAL_PROTOCOL, **RCVL_ORIGINAL},
    ("lrgp", "thesis"): {**PROTOCOL, **LRGP_THESIS},
    ("lrgp", "original"): {**ORIGINAL_PROTOCOL, **LRGP_ORIGINAL},
    ("rcrl", "thesis"): {**PROTOCOL, **RCRL_THESIS},
    ("rcrl", "original"): {**ORIGINAL_PROTOCOL, **RCRL_ORIGINAL},
    ("ddqn-her", "thesis"): {**PROTOCOL, **FLAT_THESIS},
    ("ddqn-her", "original"): {**ORIGINAL_PROTOCOL, **FLAT_ORIGINAL},
    ("ddqn", "thesis"): {**PROTOCOL, **FLAT_THESIS, **NO_HER},
    ("ddqn", "original"): {**ORIGINAL_PROTOCOL, **FLAT_ORIGINAL, **NO_HER},
}


def flatten(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


@pytest.mark.parametrize(("algo", "preset"), sorted(EXPECTED))
def test_preset_is_its_source_key_by_key(algo, preset):
    resolved = flatten(to_dict(resolve_config(algo, preset=preset)))
    for key in ("algo", "env", "seed"):
        resolved.pop(key)
    expected = EXPECTED[(algo, preset)]
    assert sorted(resolved) == sorted(expected), "a key without a source line here, or a line for no key"
    wrong = {k: (resolved[k], expected[k]) for k in expected if resolved[k] != expected[k]}
    assert not wrong, f"preset {preset} of {algo}: (resolved, source) differ: {wrong}"


def test_rcvl_learns_faster_than_the_tables_on_grids_only():
    def rates(preset: str, env: str) -> tuple[float, float]:
        agent = resolve_config("rcvl", preset=preset, env=env).agent
        return agent.low.lr, agent.high.lr

    assert rates("default", "FourRooms-15x15") == (1e-3, 1e-3)  # docs/fidelity.md, "Learning rate"
    assert rates("default", "PointMaze_Medium-v3") == (3e-4, 3e-4)  # measured on grids only
    assert resolve_config("lrgp", env="FourRooms-15x15").agent.low.lr == 3e-4
