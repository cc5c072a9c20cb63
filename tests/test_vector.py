"""The native vector env against a SyncVectorEnv of single envs: same seeds, same episodes."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import frontier_gym
from frontier_gym import ActionError, StateError
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.envs.vector import ExploreVectorEnv

N = 3
SMALL = {"world": {"width": 8.0, "height": 8.0}, "episode": {"max_steps": 12}}


def _reference(mode: AutoresetMode, **overrides) -> SyncVectorEnv:
    return SyncVectorEnv(
        [lambda: ExploreEnv("office", **{**SMALL, **overrides}) for _ in range(N)], autoreset_mode=mode
    )


def _compare(ref_out, out, step: int) -> None:
    obs_r, rew_r, term_r, trunc_r, info_r = ref_out
    obs, rew, term, trunc, info = out
    for k in obs_r:
        np.testing.assert_array_equal(obs[k], obs_r[k], err_msg=f"obs[{k}] at step {step}")
    np.testing.assert_array_equal(rew, rew_r, err_msg=f"reward at step {step}")
    np.testing.assert_array_equal(term, term_r, err_msg=f"terminated at step {step}")
    np.testing.assert_array_equal(trunc, trunc_r, err_msg=f"truncated at step {step}")
    for k in ("explored_fraction", "entropy", "step", "frontier_cells", "path_length"):
        np.testing.assert_array_equal(info[k], info_r[k], err_msg=f"info[{k}] at step {step}")


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_matches_single_envs_step_for_step(mode: AutoresetMode, threads: int) -> None:
    ref = _reference(mode)
    vec = ExploreVectorEnv(N, "office", threads=threads, autoreset_mode=mode, **SMALL)
    assert vec.metadata["autoreset_mode"] == mode
    ref_obs, _ = ref.reset(seed=11)
    obs, _ = vec.reset(seed=11)
    for k in ref_obs:
        np.testing.assert_array_equal(obs[k], ref_obs[k], err_msg=f"reset obs[{k}]")
    rng = np.random.default_rng(0)
    ended = 0
    for t in range(30):  # episodes of 12 steps: every world autoresets twice
        actions = rng.uniform(-1, 1, size=(N, 2)).astype(np.float32)
        ref_out = ref.step(actions)
        out = vec.step(actions)
        _compare(ref_out, out, t)
        ended += int((out[2] | out[3]).sum())
        if mode == AutoresetMode.SAME_STEP and (out[2] | out[3]).any():
            for k in ref_out[4]["final_obs"][0]:
                for i in np.flatnonzero(out[4]["_final_obs"]):
                    np.testing.assert_array_equal(
                        out[4]["final_obs"][i][k], ref_out[4]["final_obs"][i][k], err_msg=f"final_obs[{k}] env {i} step {t}"
                    )
    assert ended >= N * 2, "the run must exercise autoreset"


def test_thread_counts_give_identical_episodes() -> None:
    runs = []
    for threads in (1, 2):
        vec = ExploreVectorEnv(4, "cave", threads=threads, world={"width": 10.0, "height": 10.0})
        vec.reset(seed=5)
        rng = np.random.default_rng(1)
        trace = []
        for _ in range(20):
            obs, rew, *_ = vec.step(rng.uniform(-1, 1, size=(4, 2)))
            trace.append((obs["map"].copy(), rew.copy()))
        runs.append(trace)
    for t, ((m1, r1), (m2, r2)) in enumerate(zip(*runs)):
        np.testing.assert_array_equal(m1, m2, err_msg=f"map at step {t}")
        np.testing.assert_array_equal(r1, r2, err_msg=f"reward at step {t}")


def test_discrete_mode_and_spaces() -> None:
    vec = ExploreVectorEnv(2, "office", action={"mode": "discrete"}, **SMALL)
    obs, info = vec.reset(seed=0)
    assert vec.observation_space.contains(obs)
    assert vec.single_action_space == gymnasium.spaces.Discrete(5)
    obs, rew, term, trunc, info = vec.step(np.array([0, 3]))
    assert vec.observation_space.contains(obs)
    assert rew.dtype == np.float64 and term.dtype == np.bool_
    assert info["step"].tolist() == [1, 1] and info["_step"].all()


def test_make_vec_uses_the_native_entry_point() -> None:
    env = gymnasium.make_vec("frontier_gym/Office-v0", num_envs=2, vectorization_mode="vector_entry_point", **SMALL)
    assert isinstance(env, ExploreVectorEnv)
    obs, _ = env.reset(seed=0)
    assert obs["state"].shape == (2, 8)


def test_copy_false_returns_the_shared_buffers() -> None:
    vec = ExploreVectorEnv(2, "office", copy=False, **SMALL)
    first, _ = vec.reset(seed=0)
    second, *_ = vec.step(np.zeros((2, 2)))
    assert first["map"] is second["map"], "copy=False hands out the batch's own buffer"
    vec = ExploreVectorEnv(2, "office", **SMALL)
    first, _ = vec.reset(seed=0)
    before = first["map"].copy()
    vec.step(np.ones((2, 2)))
    np.testing.assert_array_equal(first["map"], before, err_msg="copy=True results stay as returned")


def test_bad_input_is_rejected_before_anything_moves() -> None:
    vec = ExploreVectorEnv(2, "office", **SMALL)
    with pytest.raises(StateError):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    with pytest.raises(ActionError, match=r"\(2, 2\)"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ActionError, match="non-finite"):
        vec.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    # The failed calls moved no world: the next step is step 1 everywhere.
    _, _, _, _, info = vec.step(np.zeros((2, 2)))
    assert info["step"].tolist() == [1, 1]
    with pytest.raises(ValueError, match="num_envs"):
        ExploreVectorEnv(0, "office")
    with pytest.raises(frontier_gym.ConfigError, match="robot.count"):
        ExploreVectorEnv(2, "office", robot={"count": 2, "spawn": ["random"]})


def test_infos_hold_every_layout_field() -> None:
    vec = ExploreVectorEnv(N, "office", **SMALL)
    fields = [f for f in vec._batch.layout() if f["kind"] == "info"]
    _, info = vec.reset(seed=3)
    _, _, _, _, info = vec.step(np.zeros((N, 2)))
    for f in fields:
        v = info[f["name"]]
        assert v.dtype == np.dtype(f["dtype"]), f["name"]
        assert v.shape == (N, 1) if f["per_robot"] else v.shape == (N,), f["name"]
        assert info["_" + f["name"]].all()
    ref = ExploreEnv("office", **SMALL)
    ref.reset(seed=3)
    *_, ref_info = ref.step(np.zeros(2))
    for f in fields:
        np.testing.assert_array_equal(info[f["name"]][0], np.asarray(ref_info[f["name"]]), err_msg=f["name"])


def test_seeds_above_2_63_match_the_single_env() -> None:
    seed = 2**64 - 2
    vec = ExploreVectorEnv(2, "office", **SMALL)
    obs, _ = vec.reset(seed=seed)
    for i, s in enumerate([seed, seed + 1]):
        ref = ExploreEnv("office", **SMALL)
        ref_obs, _ = ref.reset(seed=s)
        np.testing.assert_array_equal(obs["map"][i], ref_obs["map"])
        np.testing.assert_array_equal(obs["state"][i], ref_obs["state"])
    with pytest.raises(ValueError, match=r"2\*\*64"):
        vec.reset(seed=2**64 - 1)  # world 1 would get 2**64


def test_bad_actions_raise_action_error_naming_the_problem() -> None:
    vec = ExploreVectorEnv(2, "office", **SMALL)
    vec.reset(seed=0)
    with pytest.raises(ActionError, match="two numbers"):
        vec.step("fast")
    with pytest.raises(ActionError, match="environment 1"):
        vec.step(np.array([[0.0, 0.0], [0.0, np.inf]]))
    d = ExploreVectorEnv(2, "office", action={"mode": "discrete"}, **SMALL)
    d.reset(seed=0)
    with pytest.raises(ActionError, match=r"integers in \[0, 5\)"):
        d.step(np.array([0.5, 1.0]))
    with pytest.raises(ActionError, match="out of range"):
        d.step(np.array([0, 5]))
    with pytest.raises(ActionError, match=r"shape \(2,\); got shape \(3,\)"):
        d.step(np.zeros(3, np.int64))
    _, _, _, _, info = d.step(np.array([0, 4]))
    assert info["step"].tolist() == [1, 1]


def test_vector_simulator_commands() -> None:
    """``VectorSimulator.step``'s masks: reset some worlds, skip others, step the rest."""
    sim = frontier_gym._core.VectorSimulator("office", 3, 1, SMALL)
    sim.reset(np.array([1, 2, 3], np.uint64))
    steps = sim.buffers()["info"]["step"]
    sim.step(np.zeros((3, 2)), skip_mask=np.array([False, True, False]))
    assert steps.tolist() == [1, 0, 1]
    sim.step(
        np.zeros((3, 2)),
        reset_seeds=np.array([0, 0, 2**64 - 1], np.uint64),
        reset_mask=np.array([False, False, True]),
    )
    assert steps.tolist() == [2, 1, 0]
    with pytest.raises(ValueError, match="both reset_mask and skip_mask"):
        sim.step(np.zeros((3, 2)), np.zeros(3, np.uint64), np.ones(3, bool), np.ones(3, bool))
    with pytest.raises(ValueError, match="no reset_seeds"):
        sim.step(np.zeros((3, 2)), reset_mask=np.ones(3, bool))
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        sim.reset(np.zeros(2, np.uint64))
    assert steps.tolist() == [2, 1, 0], "rejected calls move no world"


def test_buffers_passed_back_as_masks_are_not_a_conflict() -> None:
    """A mask that is a view of the batch's own buffers is read before the step writes them."""
    sim = frontier_gym._core.VectorSimulator("office", 2, 1, {**SMALL, "episode": {"max_steps": 1}})
    sim.reset(np.array([4, 5], np.uint64))
    b = sim.buffers()
    sim.step(np.zeros((2, 2)))
    assert b["truncated"].all()
    sim.step(np.zeros((2, 2)), reset_seeds=np.array([6, 7], np.uint64), reset_mask=b["truncated"])
    assert b["info"]["step"].tolist() == [0, 0] and not b["truncated"].any()
