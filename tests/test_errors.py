"""Bad input gets the right exception type and a message naming the problem."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import frontier_gym
from conftest import SCENARIOS, tomllib
from frontier_gym import ActionError, ConfigError, MapFileError, StateError, _core

# --- exception classes ---------------------------------------------------------------------


def test_exception_hierarchy() -> None:
    assert issubclass(ConfigError, ValueError)
    assert issubclass(MapFileError, ValueError)
    assert issubclass(ActionError, ValueError)
    assert issubclass(StateError, RuntimeError)
    assert frontier_gym.ConfigError is _core.ConfigError


@pytest.mark.parametrize("exc", [ConfigError, MapFileError, ActionError, StateError])
def test_exceptions_pickle(exc: type[Exception]) -> None:
    assert exc.__module__ == "frontier_gym._core"
    again = pickle.loads(pickle.dumps(exc("message")))
    assert type(again) is exc and str(again) == "message"


# --- configuration -------------------------------------------------------------------------


def test_unknown_scenario_lists_the_shipped_ones() -> None:
    with pytest.raises(FileNotFoundError, match="office") as e:
        frontier_gym.make("ofice")
    assert "ofice" in str(e.value)
    for name in SCENARIOS:
        assert name in str(e.value)
    with pytest.raises(FileNotFoundError):
        frontier_gym.scenario_text("nope")


def test_missing_scenario_file(tmp_path) -> None:
    path = tmp_path / "nothere.toml"
    with pytest.raises(FileNotFoundError, match="nothere.toml"):
        frontier_gym.make(str(path))


def test_unknown_key_is_named() -> None:
    with pytest.raises(ConfigError, match="beamz") as e:
        frontier_gym.make("office", lidar={"beamz": 3})
    assert isinstance(e.value, ValueError)
    with pytest.raises(ConfigError, match="lidr"):
        frontier_gym.make("office", lidr={"beams": 3})


def test_out_of_range_names_the_field_and_range() -> None:
    with pytest.raises(ConfigError, match=r"lidar\.beams") as e:
        frontier_gym.make("office", lidar={"beams": 0})
    assert "[1, 8192]" in str(e.value) and "0" in str(e.value)


def test_wrong_type_override_is_a_config_error() -> None:
    with pytest.raises(ConfigError):
        frontier_gym.make("office", lidar={"beams": "many"})
    with pytest.raises(ConfigError):
        frontier_gym.make("office", lidar=3)


@pytest.mark.parametrize("value", ["many", 1.5, -1])
def test_wrong_type_override_names_the_field(value) -> None:
    with pytest.raises(ConfigError, match=r"beams"):
        frontier_gym.make("office", lidar={"beams": value})


def test_unsupported_python_type_in_override() -> None:
    with pytest.raises(TypeError, match=r"lidar\.beams"):
        frontier_gym.make("office", lidar={"beams": None})


def test_robot_count_two_rejected_by_explore_env() -> None:
    with pytest.raises(ConfigError, match=r"robot\.count"):
        frontier_gym.make("office", robot={"count": 2})


def test_unknown_render_mode_rejected() -> None:
    with pytest.raises(ValueError, match=r"render_mode must be one of \['rgb_array', 'human'\]"):
        frontier_gym.make("office", render_mode="ansi")


def test_validate_config_raises_like_make() -> None:
    with pytest.raises(ConfigError, match=r"lidar\.max_range"):
        frontier_gym.validate_config("office", {"lidar": {"max_range": -1.0}})


# Numeric fields with their valid range (closed unless noted), from env_core/src/config.rs.
FLOAT_FIELDS = {
    ("lidar", "max_range"): (0.01, 100.0, "closed"),
    ("lidar", "noise_std"): (0.0, 1.0, "closed"),
    ("lidar", "fov_deg"): (0.0, 360.0, "open_low"),
    ("robot", "max_linear_speed"): (0.0, 20.0, "open_low"),
    ("episode", "dt"): (0.001, 1.0, "closed"),
    ("episode", "explored_threshold"): (0.0, 1.0, "closed"),  # 0 = off
    ("reward", "time_penalty"): (0.0, 1e6, "closed"),
    ("map", "p_hit"): (0.5001, 0.999, "closed"),
}
INT_FIELDS = {
    ("lidar", "beams"): (1, 8192),
    ("observation", "crop_size"): (8, 512),
    ("observation", "max_frontiers"): (1, 256),
    ("robot", "count"): (1, 64),
}


@st.composite
def _bad_float(draw):
    (table, key), (lo, hi, _) = draw(st.sampled_from(sorted(FLOAT_FIELDS.items())))
    value = draw(
        st.one_of(
            st.floats(max_value=lo, exclude_max=True, allow_nan=False, allow_infinity=False, min_value=-1e9),
            st.floats(min_value=hi, exclude_min=True, allow_nan=False, allow_infinity=False, max_value=1e9),
            st.sampled_from([float("nan"), float("inf"), -float("inf")]),
        )
    )
    return table, key, value


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_bad_float())
def test_out_of_range_floats_name_their_field(case) -> None:
    table, key, value = case
    with pytest.raises(ConfigError, match=rf"{table}\.{key}"):
        frontier_gym.validate_config("office", {table: {key: value}})


@settings(max_examples=20, deadline=None)
@given(
    st.sampled_from(sorted(INT_FIELDS.items())).flatmap(
        lambda item: st.tuples(
            st.just(item[0]),
            st.one_of(st.integers(0, item[1][0] - 1) if item[1][0] > 0 else st.nothing(),
                      st.integers(item[1][1] + 1, 10**9)),
        )
    )
)
def test_out_of_range_ints_name_their_field(case) -> None:
    (table, key), value = case
    with pytest.raises(ConfigError, match=rf"{table}\.{key}"):
        frontier_gym.validate_config("office", {table: {key: value}})


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(sorted(k for k in FLOAT_FIELDS.items() if k[0] != ("map", "p_hit"))), st.floats(0.0, 1.0))
def test_in_range_floats_are_accepted(item, u) -> None:
    # (map.p_hit is left out: its upper bound also depends on map.p_max)
    (table, key), (lo, hi, kind) = item
    value = lo + u * (hi - lo)
    if kind == "open_low" and value <= lo:
        value = (lo + hi) / 2
    text = frontier_gym.validate_config("office", {table: {key: value}})
    # The effective configuration holds the value given (every key is in it anyway).
    assert tomllib.loads(text)[table][key] == pytest.approx(value, rel=1e-12), (table, key)


# --- actions -------------------------------------------------------------------------------


@pytest.fixture
def velocity_env():
    env = frontier_gym.make("office", lidar={"beams": 60})
    env.reset(seed=0)
    return env


@pytest.fixture
def discrete_env():
    env = frontier_gym.make("office", lidar={"beams": 60}, action={"mode": "discrete"})
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    ("action", "words"),
    [
        (np.array([np.nan, 0.0]), "finite"),
        (np.array([0.0, np.inf]), "finite"),
        (np.zeros(3), "shape"),
        (np.zeros((2, 2)), "shape"),
        ([1.0], "shape"),
        ("ab", "two numbers"),
        ("forward", "two numbers"),
    ],
)
def test_bad_velocity_actions(velocity_env, action, words: str) -> None:
    with pytest.raises(ActionError, match=words) as e:
        velocity_env.step(action)
    assert isinstance(e.value, ValueError)
    # the env is still usable after a rejected action
    velocity_env.step(np.zeros(2))


def test_velocity_actions_out_of_range_are_clipped(velocity_env) -> None:
    """Documented: values outside [-1, 1] are clipped, not rejected."""
    a = frontier_gym.make("office", lidar={"beams": 60})
    b = frontier_gym.make("office", lidar={"beams": 60})
    a.reset(seed=1)
    b.reset(seed=1)
    a.step(np.array([5.0, -3.0]))
    b.step(np.array([1.0, -1.0]))
    np.testing.assert_array_equal(a.robot_pose(), b.robot_pose())


@pytest.mark.parametrize(
    ("action", "words"),
    [(7, "out of range"), (-1, "out of range"), (5, "out of range"), (0.5, "integer"),
     (1.0, "integer"), ("1", "integer"), (np.array([1]), "integer"), (2**70, "integer")],
)
def test_bad_discrete_actions(discrete_env, action, words: str) -> None:
    with pytest.raises(ActionError, match=words):
        discrete_env.step(action)
    discrete_env.step(0)


def test_simulator_level_action_errors(velocity_env) -> None:
    sim = velocity_env.sim
    with pytest.raises(ActionError, match=r"shape \(1, 2\); got shape \(1, 3\)"):
        sim.step(np.zeros((1, 3)))
    with pytest.raises(ActionError, match="one action per robot"):
        sim.step(np.zeros((2, 2)))
    with pytest.raises(ActionError, match="velocity actions must be two numbers"):
        sim.step("ahead")
    with pytest.raises(ActionError, match="non-finite"):
        sim.step(np.array([[np.nan, 0.0]]))
    # One robot's action alone, as ExploreEnv passes it: the message shows that shape.
    with pytest.raises(ActionError, match=r"velocity action must be two numbers .*: shape \(2,\); got shape \(3,\)"):
        sim.step(np.zeros(3), one_robot=True)
    with pytest.raises(IndexError, match="robot index"):
        sim.observe(1)
    with pytest.raises(IndexError, match="robot index"):
        sim.scan(3)


# --- episode state -------------------------------------------------------------------------


def test_step_before_reset() -> None:
    env = frontier_gym.make("office")
    with pytest.raises(StateError, match="before reset") as e:
        env.step(np.zeros(2))
    assert isinstance(e.value, RuntimeError)
    d = frontier_gym.make("office", action={"mode": "discrete"})
    with pytest.raises(StateError):
        d.step(0)


def test_step_after_episode_end() -> None:
    env = frontier_gym.make("office", episode={"max_steps": 3})
    env.reset(seed=0)
    for i in range(3):
        _, _, terminated, truncated, _ = env.step(np.zeros(2))
        assert truncated == (i == 2) and not terminated
    assert env.sim.done
    with pytest.raises(StateError, match="ended"):
        env.step(np.zeros(2))
    # reset revives it
    env.reset(seed=1)
    assert not env.sim.done
    env.step(np.zeros(2))


def test_bad_seeds() -> None:
    import gymnasium

    env = frontier_gym.make("office")
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*64\), got 18446744073709551616"):
        env.reset(seed=2**64)
    # Negative seeds are refused by Gymnasium's own seeding, before the simulator sees them.
    with pytest.raises(gymnasium.error.Error, match="greater or equal to zero"):
        env.reset(seed=-1)
    env.reset(seed=2**64 - 1)  # the largest seed is accepted


def test_save_png_rejects_bad_shapes(tmp_path) -> None:
    with pytest.raises(ValueError, match="shape"):
        _core.save_png(tmp_path / "x.png", np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(ValueError, match="shape"):
        _core.save_png(tmp_path / "x.png", np.zeros((0, 4, 3), np.uint8))
    with pytest.raises(OSError):
        _core.save_png(tmp_path / "no_dir" / "x.png", np.zeros((4, 4, 3), np.uint8))


def test_save_png_write_error_message(tmp_path) -> None:
    with pytest.raises(OSError) as e:
        _core.save_png(tmp_path / "no_dir" / "x.png", np.zeros((4, 4, 3), np.uint8))
    # The message names the path it could not write and why, not a read failure.
    message = str(e.value)
    assert str(tmp_path / "no_dir" / "x.png") in message and "No such file" in message, message
    assert "read" not in message, message


def test_observe_before_reset_is_a_state_error() -> None:
    sim = _core.Simulator("office")
    with pytest.raises(StateError):
        sim.observe(0)


def test_scan_before_reset_is_a_state_error() -> None:
    sim = _core.Simulator("office")
    with pytest.raises(StateError):
        sim.scan(0)


def test_policy_act_before_reset_is_a_state_error() -> None:
    sim = _core.Simulator("office")
    with pytest.raises(StateError):
        _core.NearestFrontierPolicy().act(sim)


def test_read_access_before_reset_does_not_fail() -> None:
    sim = _core.Simulator("office")
    assert not sim.done
    assert sim.poses().shape == (0, 3)
    assert sim.frontier_cells().shape == (0, 2)
    assert (sim.belief_logodds() == -32768).all()
    assert sim.render().dtype == np.uint8


def test_cave_without_free_space_names_the_fields_to_change() -> None:
    """Almost no rock at features of 3 m in a 9 m cave smooths away every open cell: the error
    names `world.cave.fill` and the feature size, the two values that would fix it."""
    with pytest.raises(ConfigError, match=r"world\.cave\.fill.*no free space") as e:
        env = frontier_gym.make("cave", world={"width": 9.0, "height": 9.0, "cave": {"fill": 0.01, "feature_size": 3.0}})
        env.reset(seed=0)
    assert "feature_size = 3 m" in str(e.value), str(e.value)


def test_a_lidar_range_too_short_to_see_a_cell_is_rejected() -> None:
    """Regression: ``lidar.max_range = 1e-200`` was accepted and put NaN into the frontier table."""
    with pytest.raises(ConfigError, match=r"lidar\.max_range.*\[0\.01, 100\]"):
        frontier_gym.make("office", lidar={"max_range": 1e-200})


def test_render_sizes_beyond_the_limit_are_value_errors() -> None:
    """Regression: ``render(max_side=10**6)`` aborted the interpreter (an allocation of 3 TB) and
    ``2**40`` raised a PanicException."""
    sim = _core.Simulator("office")
    sim.reset(0)
    for side in (10**6, 2**40, 2**64 - 1):
        with pytest.raises(ValueError, match=r"max_side must be in \[16, 8192\]"):
            sim.render(max_side=side)
    assert sim.render(max_side=64).shape[2] == 3


def test_thread_counts_beyond_the_limit_are_config_errors() -> None:
    """Regression: ``threads`` was never checked, ``threads=10000`` spawned OS threads for minutes."""
    with pytest.raises(ConfigError, match=r"threads.*\[0, 256\].*10000"):
        _core.VectorSimulator("office", 2, 10000)
