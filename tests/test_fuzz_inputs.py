"""Property-based checks of everything a user hands the command line: whatever a study file, a map
file, a ``--set`` value or a checkpoint's state.json holds, the command either works or ends with one
line and exit 2 (a corrupt checkpoint: exit 1 or 2), never a traceback. Bounded to a few seconds."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from helpers import train
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from subgoal.cli import main

FUZZ = settings(
    max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck), derandomize=True
)

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20),
)
plain_data = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=10), inner, max_size=4)),
    max_leaves=20,
)
near_studies = st.fixed_dictionaries(
    {
        "name": st.sampled_from(["ok", "../x", "", "a/b"]) | plain_data,
        "algos": st.sampled_from([["ddqn"], ["nope"], [], "ddqn"]) | plain_data,
    },
    optional={
        "envs": st.sampled_from([["Empty-5x5"], ["Nowhere-3x3"], [], ["Maze-4x4-s0"], [1]]),
        "seeds": plain_data,
        "episodes": plain_data,
        "grid": st.one_of(plain_data, st.just({"agent.q.lr": [0.001, "0.001"]})),
        "set": plain_data,
        "claims": plain_data,
        "preset": st.sampled_from(["default", "thesis", "nope", 3]),
        "seeds_per_algo": plain_data,
        "algo_set": plain_data,
        "env_set": plain_data,
        "thesis": plain_data,
    },
)


def assert_clean(capsys, status: int, allowed=(0, 2)) -> None:
    err = capsys.readouterr().err.strip()
    assert status in allowed, err
    assert "Traceback" not in err
    if status:
        assert err and "\n" not in err, err


@FUZZ
@given(spec=st.one_of(plain_data, near_studies))
def test_any_study_file_is_read_or_refused_in_one_line(tmp_path_factory, capsys, spec):
    path = tmp_path_factory.mktemp("study") / "s.yaml"
    path.write_text(yaml.safe_dump(spec, allow_unicode=True))
    assert_clean(capsys, main(["study", str(path), "--status", "--out", str(path.parent / "o")]))


@FUZZ
@given(text=st.text(alphabet="#.\n \t\ufeffx", max_size=60) | st.binary(max_size=40).map(lambda b: b.decode("latin-1")))
def test_any_map_file_is_a_world_or_refused_in_one_line(tmp_path_factory, capsys, text):
    path = tmp_path_factory.mktemp("map") / "m.txt"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    assert_clean(capsys, main(["oracle", str(path)]))


@FUZZ
@given(
    key=st.sampled_from(
        ["agent.q.lr", "agent.q.hidden", "protocol.episodes", "protocol.test_at", "seed", "agent.nope"]
    ),
    value=st.text(max_size=25),
)
def test_any_set_value_is_taken_or_refused_in_one_line(tmp_path_factory, capsys, key, value):
    out = tmp_path_factory.mktemp("set") / "r"
    argv = ["train", "--algo", "ddqn", "--env", "Empty-5x5", "--episodes", "1", "--out", str(out), "--quiet"]
    argv += ["--set", "protocol.eval_every=1", "--set", "protocol.checkpoint_every=1"]
    argv += ["--set", "protocol.test_episodes=2", "--set", f"{key}={value}"]
    assert_clean(capsys, main(argv))


@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory) -> Path:
    run = train(tmp_path_factory.mktemp("ckpt"), "run", episodes=25)
    (run / "test.json").unlink()
    return run


@FUZZ
@given(
    meta=plain_data
    | st.fixed_dictionaries(
        {"format": st.just("subgoal-checkpoint/1")},
        optional={"episode": plain_data, "identity": plain_data, "sha256": plain_data, "state": plain_data},
    )
)
def test_any_checkpoint_state_is_loaded_or_refused_in_one_line(tmp_path_factory, capsys, checkpointed, meta):
    run = tmp_path_factory.mktemp("copy") / "run"
    shutil.copytree(checkpointed, run)
    next((run / "checkpoints").glob("ep-*")).joinpath("state.json").write_text(json.dumps(meta))
    assert_clean(capsys, main(["eval", str(run), "--episodes", "2"]), allowed=(1, 2))
