"""The utility baseline on the hotel arena within the scenario's step budget (slow): two robots
from the lobby explore 95 % on every test seed, and random frontier choice does not."""

from __future__ import annotations

import pytest

from conftest import effective_config
from frontier_gym._core import Simulator
from frontier_gym.evaluation.evaluate import run_episode

SEEDS = [0, 1, 2]


@pytest.mark.slow
def test_utility_explores_95_percent_of_the_hotel_on_every_seed() -> None:
    budget = effective_config(Simulator("hotel"))["episode"]["max_steps"]
    for seed in SEEDS:
        run = run_episode("hotel", 2, "utility:n=1", seed, budget)
        assert run["steps_to_95"] is not None, f"seed {seed}: explored only {run['explored_fraction']:.3f} in {budget} steps"
        random = run_episode("hotel", 2, "random", seed, 600)
        utility_at_600 = run["coverage"][600]
        assert utility_at_600 > random["explored_fraction"] + 0.1, (
            f"seed {seed}: utility {utility_at_600:.3f} vs random {random['explored_fraction']:.3f} at step 600"
        )
