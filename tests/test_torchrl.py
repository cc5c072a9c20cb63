"""TorchRL's wrappers over every env: ``GymEnv`` by id, ``GymWrapper`` over the single and the
vector env, ``PettingZooWrapper``, each checked with ``check_env_specs`` and a rollout."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torchrl")

from gymnasium.vector import AutoresetMode  # noqa: E402
from torchrl.envs import GymEnv, GymWrapper, PettingZooWrapper  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import frontier_gym  # noqa: E402
from frontier_gym.envs.vector import ExploreVectorEnv  # noqa: E402

SMALL = {
    "world": {"width": 8.0, "height": 8.0},
    "lidar": {"beams": 90},
    "observation": {"crop_size": 16, "global_size": 16, "max_frontiers": 4},
}


def test_gym_env_by_registered_id() -> None:
    env = GymEnv("frontier_gym/Office-v0", episode={"max_steps": 10}, **SMALL)
    check_env_specs(env)
    rollout = env.rollout(12)
    assert rollout["next", "done"].any(), "the 10-step episode ends inside the rollout"
    assert rollout["next", "map"].shape == (rollout.batch_size[0], 5, 16, 16)


def test_gym_wrapper_over_the_single_env() -> None:
    env = GymWrapper(frontier_gym.make("office", observation_format="flat", **SMALL))
    check_env_specs(env)
    rollout = env.rollout(5)
    assert rollout["next", "observation"].shape[-1] == env.observation_spec["observation"].shape[-1]


def test_gym_wrapper_over_the_vector_env_without_autoreset() -> None:
    """TorchRL's preferred mode: it resets ended worlds itself with ``reset_mask``."""
    venv = ExploreVectorEnv(2, "office", autoreset_mode=AutoresetMode.DISABLED, episode={"max_steps": 5}, **SMALL)
    env = GymWrapper(venv)
    assert env.batch_size == (2,)
    check_env_specs(env)
    rollout = env.rollout(12, break_when_any_done=False)
    assert rollout.batch_size == (2, 12)
    assert int(rollout["next", "done"].sum()) == 4, "each world ends at steps 5 and 10"
    elapsed = rollout["next", "observation"][..., -1]  # the `state` key (TorchRL renames it): elapsed fraction
    assert bool((elapsed[:, 5] < elapsed[:, 4]).all()), "the worlds restarted after step 5"


def test_gym_wrapper_over_the_vector_env_with_same_step_autoreset() -> None:
    venv = ExploreVectorEnv(
        2, "office", autoreset_mode=AutoresetMode.SAME_STEP, observation_format="flat", episode={"max_steps": 5}, **SMALL
    )
    env = GymWrapper(venv)
    check_env_specs(env)
    rollout = env.rollout(12, break_when_any_done=False)
    assert int(rollout["next", "done"].sum()) == 4


def test_pettingzoo_wrapper() -> None:
    env = PettingZooWrapper(
        frontier_gym.parallel_env("hotel", lidar={"beams": 90}, observation={"crop_size": 16, "global_size": 16},
                                  episode={"max_steps": 6}),
        use_mask=True,
    )
    check_env_specs(env)
    rollout = env.rollout(10)
    assert rollout["next", "robot", "info", "robot_rewards"].shape[-1] == 2
    assert bool(rollout["next", "done"][-1].all())
    np.testing.assert_array_equal(rollout["robot", "observation", "map"].shape[-3:], (5, 16, 16))


def test_gym_wrapper_reads_the_native_batch_as_it_reads_a_sync_vector_env() -> None:
    """The same rollout from the native batch and from Gymnasium's ``SyncVectorEnv`` of single
    envs: the final observations and infos follow one convention."""
    from gymnasium.vector import SyncVectorEnv

    kw = {"observation_format": "flat", "episode": {"max_steps": 5}, **SMALL}
    rollouts = []
    for venv in (
        SyncVectorEnv([lambda: frontier_gym.make("office", **kw) for _ in range(2)], autoreset_mode=AutoresetMode.SAME_STEP),
        ExploreVectorEnv(2, "office", autoreset_mode=AutoresetMode.SAME_STEP, **kw),
    ):
        env = GymWrapper(venv)
        env.set_seed(7)  # world i gets seed 7 + i in both
        stand_still = env.action_spec.zero()
        rollouts.append(env.rollout(8, policy=lambda td: td.set("action", stand_still), break_when_any_done=False))
    sync, native = rollouts
    np.testing.assert_array_equal(native["next", "observation"].numpy(), sync["next", "observation"].numpy())
    np.testing.assert_array_equal(native["next", "done"].numpy(), sync["next", "done"].numpy())
