"""Gymnasium's conventions, checked with Gymnasium itself: the vector env's infos as
``SyncVectorEnv`` builds them, ``make_vec`` in every mode, ``env.spec``, keyword errors, the
observation formats under Gymnasium's observation wrappers, action types, seeds."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import frontier_gym
from frontier_gym import ActionError, ConfigError, StateError
from frontier_gym.core.formats import OBSERVATION_FORMATS
from frontier_gym.core.spec import CONFIG_TABLES
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.envs.vector import ExploreVectorEnv
from frontier_gym.errors import UnexpectedArgumentError

SMALL = {
    "world": {"width": 8.0, "height": 8.0},
    "lidar": {"beams": 90},
    "observation": {"crop_size": 32, "global_size": 32},
}


def _single(**kw):
    return ExploreEnv("office", **{**SMALL, **kw})


# -- vector infos ------------------------------------------------------------------------------


def test_same_step_final_obs_and_final_info_are_built_as_sync_vector_env_builds_them() -> None:
    n = 3
    kw = {**SMALL, "episode": {"max_steps": 4}}
    ref = SyncVectorEnv([lambda: ExploreEnv("office", **kw) for _ in range(n)], autoreset_mode=AutoresetMode.SAME_STEP)
    vec = ExploreVectorEnv(n, "office", autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    ref.reset(seed=3)
    vec.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(4):
        actions = rng.uniform(-1, 1, size=(n, 2)).astype(np.float32)
        *_, ref_info = ref.step(actions)
        *_, info = vec.step(actions)
    assert "final_obs" in ref_info and "final_obs" in info, "every world ends at step 4"
    fo, ref_fo = info["final_obs"], ref_info["final_obs"]
    assert fo.dtype == object and fo.shape == (n,) == ref_fo.shape
    np.testing.assert_array_equal(info["_final_obs"], ref_info["_final_obs"])
    for i in range(n):
        for k in ref_fo[i]:
            np.testing.assert_array_equal(fo[i][k], ref_fo[i][k], err_msg=f"final_obs[{i}][{k!r}]")
    fi, ref_fi = info["final_info"], ref_info["final_info"]
    assert set(fi) == set(ref_fi), "the same fields and masks"
    for k in ("explored_fraction", "entropy", "step", "path_length", "overlap_area", "overlap_fraction"):
        np.testing.assert_array_equal(fi[k], ref_fi[k], err_msg=f"final_info[{k!r}]")
        np.testing.assert_array_equal(fi["_" + k], ref_fi["_" + k])
    for k in ("robot_gains", "robot_rewards"):
        assert fi[k].shape == ref_fi[k].shape == (n, 1) and fi[k].dtype == ref_fi[k].dtype == np.float64
        np.testing.assert_array_equal(fi[k], ref_fi[k], err_msg=f"final_info[{k!r}]")


def test_final_obs_is_none_for_worlds_that_did_not_end() -> None:
    vec = ExploreVectorEnv(2, "office", autoreset_mode="SameStep", **SMALL, episode={"max_steps": 3})
    vec.reset(seed=[0, 1])
    vec.step(np.zeros((2, 2)))
    vec.reset(options={"reset_mask": np.array([True, False])})  # world 0 restarts: one step behind
    vec.step(np.zeros((2, 2)))
    _, _, terminated, truncated, info = vec.step(np.zeros((2, 2)))
    assert (terminated | truncated).tolist() == [False, True]
    assert info["final_obs"][0] is None and info["final_obs"][1] is not None
    assert info["_final_obs"].tolist() == [False, True] == info["final_info"]["_step"].tolist()
    assert info["final_info"]["step"].tolist() == [0, 3] and info["step"].tolist() == [2, 0]


def test_vector_infos_carry_every_field_of_the_single_env() -> None:
    env = _single()
    _, single_reset = env.reset(seed=0)
    *_, single_step = env.step(np.zeros(2))
    vec = ExploreVectorEnv(2, "office", **SMALL)
    _, reset_info = vec.reset(seed=0)
    *_, step_info = vec.step(np.zeros((2, 2)))
    for name in ("overlap_area", "overlap_fraction", "robot_gains", "robot_rewards"):
        assert name in step_info and step_info["_" + name].all(), name
        assert name in reset_info, name
    assert set(single_step) <= {k for k in step_info if not k.startswith("_")}
    assert step_info["robot_gains"].shape == (2, 1) and step_info["overlap_area"].shape == (2,)
    np.testing.assert_allclose(step_info["robot_gains"][0, 0], single_step["robot_gains"][0])
    assert step_info["explored_fraction"][0] == single_step["explored_fraction"]


def test_disabled_autoreset_leaves_ended_worlds_to_the_caller() -> None:
    vec = ExploreVectorEnv(2, "office", autoreset_mode=AutoresetMode.DISABLED, **SMALL, episode={"max_steps": 2})
    assert vec.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    vec.reset(seed=0)
    vec.step(np.zeros((2, 2)))
    _, _, _, truncated, info = vec.step(np.zeros((2, 2)))
    assert truncated.all() and "final_obs" not in info
    with pytest.raises(StateError, match="reset_mask"):
        vec.step(np.zeros((2, 2)))
    obs, info = vec.reset(options={"reset_mask": np.array([True, True])})
    assert (info["step"] == 0).all()
    _, _, _, truncated, _ = vec.step(np.zeros((2, 2)))
    assert not truncated.any()


# -- make, make_vec, spec ------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["sync", "async", "vector_entry_point"])
def test_make_vec_in_every_mode_with_max_episode_steps(mode: str) -> None:
    autoreset = {"autoreset_mode": AutoresetMode.SAME_STEP}
    extra = {"vector_kwargs": autoreset} if mode != "vector_entry_point" else autoreset
    venv = gym.make_vec(
        "frontier_gym/Office-v0", num_envs=2, vectorization_mode=mode, max_episode_steps=5, **SMALL, **extra
    )
    try:
        assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        assert venv.metadata["render_fps"] == ExploreEnv.metadata["render_fps"]
        if mode == "vector_entry_point":
            assert isinstance(venv, ExploreVectorEnv) and venv.spec.max_episode_steps == 5
        venv.reset(seed=0)
        for t in range(5):
            _, _, terminated, truncated, info = venv.step(venv.action_space.sample())
            assert truncated.all() == (t == 4), f"step {t + 1}: truncated {truncated}"
        assert info["final_obs"][0]["map"].shape == venv.single_observation_space["map"].shape
    finally:
        venv.close()


def test_vector_entry_point_rejects_unknown_keywords_as_type_errors() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'"):
        gym.make_vec("frontier_gym/Office-v0", num_envs=2, vectorization_mode="vector_entry_point", frameskip=2)


def test_spec_reports_where_episodes_are_truncated() -> None:
    env = gym.make("frontier_gym/Office-v0")
    assert env.spec.max_episode_steps == env.unwrapped.sim.max_steps == 2000
    env = gym.make("frontier_gym/Explore-v0", config="cave", episode={"max_steps": 50})
    assert env.spec.max_episode_steps == 50
    env = gym.make("frontier_gym/Office-v0", max_episode_steps=3, **SMALL)
    assert env.spec.max_episode_steps == 3
    env.reset(seed=0)
    truncated = [env.step(np.zeros(2, np.float32))[3] for _ in range(3)]
    assert truncated == [False, False, True]
    direct = frontier_gym.make("office", max_episode_steps=4, **SMALL)
    assert direct.sim.max_steps == 4


def test_unknown_keywords_are_type_errors_naming_what_is_allowed() -> None:
    from frontier_gym.envs.parallel import ExploreParallelEnv
    from frontier_gym.sb3.vec_env import ExploreVecEnv

    for make in (ExploreEnv, frontier_gym.make, lambda **k: ExploreVectorEnv(1, **k), ExploreParallelEnv,
                 lambda **k: ExploreVecEnv(1, **k)):
        with pytest.raises(UnexpectedArgumentError, match=r"unexpected keyword argument 'frameskip'.* lidar") as e:
            make(frameskip=4)
        assert isinstance(e.value, TypeError) and isinstance(e.value, ConfigError)
        assert "\n" not in str(e.value)
    with pytest.raises(TypeError, match="frameskip"):
        gym.make("frontier_gym/Office-v0", frameskip=4)


def test_the_scenario_tables_are_the_simulators() -> None:
    for table in CONFIG_TABLES:
        if table != "name":
            frontier_gym.validate_config("office", {table: {}})
    with pytest.raises(ConfigError) as e:
        frontier_gym.validate_config("office", {"frameskip": 1})
    for table in CONFIG_TABLES:
        assert f"`{table}`" in str(e.value)


# -- observation formats -------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", OBSERVATION_FORMATS)
def test_every_observation_format_passes_the_env_checker(fmt: str) -> None:
    env = _single(observation_format=fmt)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=4)
    assert env.observation_space.contains(obs)


def test_formats_hold_the_same_numbers() -> None:
    native = _single()
    obs, _ = native.reset(seed=8)
    last = _single(observation_format="channels_last").reset(seed=8)[0]
    image = _single(observation_format="image").reset(seed=8)[0]
    flat_env = _single(observation_format="flat")
    flat = flat_env.reset(seed=8)[0]
    np.testing.assert_array_equal(last["map"], obs["map"].transpose(1, 2, 0))
    np.testing.assert_array_equal(last["global_map"], obs["global_map"].transpose(1, 2, 0))
    np.testing.assert_array_equal(last["frontiers"], obs["frontiers"])
    np.testing.assert_array_equal(image, obs["map"].transpose(1, 2, 0))
    np.testing.assert_array_equal(flat, gym.spaces.flatten(native.observation_space, obs))
    assert flat.dtype == np.float32 and flat_env.observation_space.shape == flat.shape
    # FlattenObservation over the Dict gives the same vector.
    wrapped = gym.wrappers.FlattenObservation(_single())
    np.testing.assert_array_equal(wrapped.reset(seed=8)[0], flat)


def test_gymnasium_observation_wrappers_accept_the_box_formats() -> None:
    resized = gym.wrappers.ResizeObservation(_single(observation_format="image"), (16, 16))
    obs, _ = resized.reset(seed=0)
    assert obs.shape == (16, 16, 5) and resized.observation_space.contains(obs)
    stacked = gym.wrappers.FrameStackObservation(_single(observation_format="image"), 4)
    assert stacked.reset(seed=0)[0].shape == (4, 32, 32, 5)
    normalized = gym.wrappers.NormalizeObservation(_single(observation_format="flat"))
    normalized.reset(seed=0)
    obs, *_ = normalized.step(np.zeros(2, np.float32))
    assert obs.dtype == np.float32 and np.isfinite(obs).all()
    typed = gym.wrappers.DtypeObservation(_single(observation_format="image"), np.float32)
    assert typed.reset(seed=0)[0].dtype == np.float32
    with pytest.raises(ConfigError, match="observation_format must be one of 'dict', 'channels_last', 'image', 'flat'"):
        _single(observation_format="nchw")


@pytest.mark.parametrize("fmt", ["channels_last", "image", "flat"])
def test_vector_env_formats_match_the_single_env(fmt: str) -> None:
    vec = ExploreVectorEnv(2, "office", observation_format=fmt, **SMALL)
    assert vec.single_observation_space == _single(observation_format=fmt).observation_space
    obs, _ = vec.reset(seed=10)
    assert vec.observation_space.contains(obs)
    for i in range(2):
        ref, _ = _single(observation_format=fmt).reset(seed=10 + i)
        if isinstance(ref, dict):
            for k in ref:
                np.testing.assert_array_equal(obs[k][i], ref[k])
        else:
            np.testing.assert_array_equal(obs[i], ref)


# -- actions and seeds ---------------------------------------------------------------------------

BAD_ACTIONS = [
    ("string", lambda n: "ab", "string"),
    ("complex", lambda n: np.zeros((n, 2), complex) if n else np.zeros(2, complex), "complex"),
    ("bool", lambda n: np.zeros((n, 2), bool) if n else np.zeros(2, bool), "booleans"),
    ("masked", lambda n: np.ma.masked_array(np.zeros((max(n, 1), 2)), mask=True)[: n or 1].reshape((n, 2) if n else (2,)), "masked"),
    ("none", lambda n: None, "None"),
]


@pytest.mark.parametrize(("kind", "build", "words"), BAD_ACTIONS, ids=[b[0] for b in BAD_ACTIONS])
def test_bad_action_types_are_action_errors_in_the_single_and_the_vector_env(kind, build, words) -> None:
    env = _single()
    env.reset(seed=0)
    with pytest.raises(ActionError, match=words) as e:
        env.step(build(0))
    assert "two numbers in [-1, 1]" in str(e.value)
    vec = ExploreVectorEnv(2, "office", **SMALL)
    vec.reset(seed=0)
    with pytest.raises(ActionError, match=words) as e:
        vec.step(build(2))
    assert "two numbers in [-1, 1]" in str(e.value) and "one per world" in str(e.value)


def test_bad_index_actions_name_the_range() -> None:
    vec = ExploreVectorEnv(2, "office", **SMALL, action={"mode": "discrete"})
    vec.reset(seed=0)
    with pytest.raises(ActionError, match=r"booleans .*integers in \[0, 5\), one per world"):
        vec.step(np.array([True, False]))
    env = _single(action={"mode": "frontier"})
    env.reset(seed=0)
    with pytest.raises(ActionError, match=r"integers in \[0, 16\)"):
        env.step(True)


def test_a_rejected_vector_step_keeps_the_seed_of_a_world_waiting_to_reset() -> None:
    def run(reject: bool) -> np.ndarray:
        vec = ExploreVectorEnv(2, "office", **SMALL, episode={"max_steps": 2})
        vec.reset(seed=0)
        vec.step(np.zeros((2, 2)))
        vec.reset(options={"reset_mask": np.array([True, False])})  # world 0 one step behind
        vec.step(np.zeros((2, 2)))  # world 1 ends: the next step resets it, world 0 steps
        if reject:
            for bad in (np.zeros((2, 3)), np.zeros((2, 2), bool), np.full((2, 2), np.nan)):
                with pytest.raises(ActionError):
                    vec.step(bad)
        obs, *_ = vec.step(np.zeros((2, 2)))
        return obs["map"]

    np.testing.assert_array_equal(run(True), run(False))


def test_one_seed_range_everywhere() -> None:
    from frontier_gym.envs.parallel import ExploreParallelEnv
    from frontier_gym.sb3.vec_env import ExploreVecEnv

    top = 2**64 - 1
    _single().reset(seed=top)
    ExploreParallelEnv("office", **SMALL).reset(seed=top)
    ExploreVectorEnv(1, "office", **SMALL).reset(seed=top)
    ExploreVectorEnv(2, "office", **SMALL).reset(seed=[top, 0])
    resets = [
        lambda s: _single().reset(seed=s),
        lambda s: ExploreParallelEnv("office", **SMALL).reset(seed=s),
        lambda s: ExploreVectorEnv(2, "office", **SMALL).reset(seed=s),
        lambda s: ExploreVectorEnv(2, "office", **SMALL).reset(seed=[0, s]),
        lambda s: ExploreVecEnv(2, "office", **SMALL).seed(s),
    ]
    for reset in resets:
        for bad in (2**64, -1, 1.5, True):
            with pytest.raises(ValueError, match=r"\[0, 2\*\*64\)"):
                reset(bad)
    with pytest.raises(ValueError, match="world i gets seed \\+ i"):
        ExploreVectorEnv(2, "office", **SMALL).reset(seed=top)


def test_an_id_with_the_module_prefix_needs_no_import_and_register_envs_is_a_no_op() -> None:
    # Gymnasium imports the module named before ':' (what SubprocVecEnv workers built by id
    # need); `gymnasium.register_envs(frontier_gym)` keeps linters from removing the import.
    code = (
        "import gymnasium\n"
        "env = gymnasium.make('frontier_gym:frontier_gym/Office-v0', episode={'max_steps': 5})\n"
        "assert env.spec.max_episode_steps == 5\n"
        "import frontier_gym\n"
        "gymnasium.register_envs(frontier_gym)\n"
        "print(sorted(i for i in gymnasium.registry if i.startswith('frontier_gym/')))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "frontier_gym/Office-v0" in proc.stdout and "frontier_gym/Explore-v0" in proc.stdout
