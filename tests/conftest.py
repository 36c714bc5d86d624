import os

import pytest
import torch

torch.set_num_threads(1)
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def small_protocol():
    """Overrides for a fast run: frequent evaluations, a short final test."""
    return {
        "protocol": {
            "eval_every": 25,
            "eval_episodes": 20,
            "test_episodes": 50,
            "checkpoint_every": 25,
            "checkpoint_seconds": 0,
        }
    }
