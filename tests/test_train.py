"""Learning: a short PPO run explores measurably more than random actions (slow)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from frontier_gym.train import evaluate, train

# Small worlds and observations so that a CPU run of a few minutes learns something.
SMALL = {
    "world": {"width": 10.0, "height": 10.0},
    "episode": {"max_steps": 200},
    "observation": {"crop_size": 36, "global_size": 36, "crop_resolution": 0.3},
}


@pytest.mark.slow
def test_ppo_explores_more_than_random(tmp_path: Path) -> None:
    path = train(
        scenario="office",
        timesteps=12_000,
        envs=4,
        out=str(tmp_path / "run"),
        seed=0,
        checkpoint_every=6_000,
        progress=False,
        **SMALL,
    )
    assert path.exists()
    assert list((tmp_path / "run" / "checkpoints").glob("ppo_*.zip")), "checkpoints were written"
    seeds = [900, 901, 902, 903]
    trained = [r["explored_fraction"] for r in evaluate(str(path), "office", seeds, 150, **SMALL)]
    random = [r["explored_fraction"] for r in evaluate(None, "office", seeds, 150, **SMALL)]
    assert np.mean(trained) > np.mean(random) + 0.05, f"trained {trained} vs random {random}"

    # The evaluation command takes the model file like any baseline, on the same seeds.
    from frontier_gym.evaluate import run_episode

    run = run_episode("office", 1, f"model:{path}", 900, 150, **SMALL)
    assert run["explored_fraction"] == pytest.approx(trained[0]), "eval replays the model deterministically"
