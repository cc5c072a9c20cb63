"""Observation contents rebuilt independently with numpy from the read-access arrays.

The simulator keeps per-block counts incrementally (from the changed cells); these tests
recompute every map view from scratch and compare, after every step of random episodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import frontier_gym
from conftest import SCENARIOS, effective_config, small_env


def _block_counts(states: np.ndarray, frontier: np.ndarray, k: int) -> np.ndarray:
    """(nby, nbx, 5) counts [unknown, free, occupied, uncertain, frontier] of k × k blocks;
    edge blocks count only their cells on the map."""
    h, w = states.shape
    nby, nbx = -(-h // k), -(-w // k)
    padded = np.full((nby * k, nbx * k), 255, np.uint8)
    padded[:h, :w] = states
    fpad = np.zeros((nby * k, nbx * k), bool)
    fpad[:h, :w] = frontier
    out = np.zeros((nby, nbx, 5), np.int64)
    for s in range(4):
        out[..., s] = (padded == s).reshape(nby, k, nbx, k).sum(axis=(1, 3))
    out[..., 4] = fpad.reshape(nby, k, nbx, k).sum(axis=(1, 3))
    return out


def _paint(counts: np.ndarray, x0: int, y0: int, side: int, k: int) -> np.ndarray:
    """The (5, side, side) view of blocks (x0 + col, y0 + row) like the documented channels."""
    nby, nbx, _ = counts.shape
    out = np.zeros((5, side, side), np.float64)
    rows = np.arange(side)[:, None] + y0
    cols = np.arange(side)[None, :] + x0
    on = (rows >= 0) & (rows < nby) & (cols >= 0) & (cols < nbx)
    c = np.zeros((side, side, 5), np.float64)
    c[on] = counts[np.broadcast_to(rows, (side, side))[on], np.broadcast_to(cols, (side, side))[on]]
    total = c[..., :4].sum(axis=-1)
    area = np.divide(255.0, total, out=np.zeros_like(total), where=total > 0)
    line = 255.0 / k
    out[0] = c[..., 1] * area
    out[1] = np.where(on, np.minimum(c[..., 2] * line, 255.0), 255.0)
    out[2] = c[..., 0] * area
    out[3] = np.minimum(c[..., 4] * line, 255.0)
    return np.floor(out + 0.5)


def _frontier_mask(env) -> np.ndarray:
    mask = np.zeros(env.sim.shape, bool)
    cells = env.sim.frontier_cells()
    mask[cells[:, 1], cells[:, 0]] = True
    return mask


def _expected_views(env):
    sim = env.sim
    cfg = effective_config(env)
    obs_cfg = cfg["observation"]
    res = sim.resolution
    h, w = sim.shape
    states = sim.cell_states()
    frontier = _frontier_mask(env)
    x, y, _ = sim.poses()[0]
    ox, oy = sim.origin
    ix, iy = math.floor((x - ox) / res), math.floor((y - oy) / res)

    k_crop = round(obs_cfg["crop_resolution"] / res)
    s = obs_cfg["crop_size"]
    counts = _block_counts(states, frontier, k_crop)
    cx, cy = ix // k_crop, iy // k_crop
    crop = _paint(counts, cx - s // 2, cy - s // 2, s, k_crop)
    crop[4, s // 2, s // 2] = 255

    g = obs_cfg["global_size"]
    k_global = max(1, -(-max(w, h) // g))
    gcounts = _block_counts(states, frontier, k_global)
    glob = _paint(gcounts, 0, 0, g, k_global)
    glob[4, iy // k_global, ix // k_global] = 255
    return crop, glob


def _assert_views(env, obs) -> None:
    crop, glob = _expected_views(env)
    for key, want in (("map", crop), ("global_map", glob)):
        got = obs[key].astype(np.int64)
        diff = np.abs(got - want)
        assert diff.max() <= 1, (
            f"{key}: channel/row/col {np.unravel_index(diff.argmax(), diff.shape)} is "
            f"{got.flat[diff.argmax()]}, expected {want.flat[diff.argmax()]}"
        )


@pytest.mark.parametrize("name", SCENARIOS)
def test_map_views_match_the_belief_map(name: str) -> None:
    env = small_env(name)
    env.action_space.seed(2)
    obs, _ = env.reset(seed=2)
    _assert_views(env, obs)
    for _ in range(60):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        _assert_views(env, obs)
        if terminated or truncated:
            obs, _ = env.reset()
            _assert_views(env, obs)


@pytest.mark.parametrize("name", SCENARIOS)
def test_map_views_full_size(name: str) -> None:
    env = frontier_gym.make(name)
    env.action_space.seed(5)
    obs, _ = env.reset(seed=5)
    for _ in range(20):
        obs, *_ = env.step(env.action_space.sample())
    _assert_views(env, obs)


def test_crop_covers_the_sensor_range() -> None:
    for name in SCENARIOS:
        cfg = effective_config(frontier_gym.make(name))
        half_width = cfg["observation"]["crop_size"] * cfg["observation"]["crop_resolution"] / 2
        assert half_width >= cfg["lidar"]["max_range"], name


def _expected_frontier_table(env) -> np.ndarray:
    sim = env.sim
    cfg = effective_config(env)
    r = cfg["lidar"]["max_range"]
    k = cfg["observation"]["max_frontiers"]
    x, y, theta = sim.poses()[0]
    c, s = math.cos(theta), math.sin(theta)

    def to_robot(p):
        dx, dy = p[0] - x, p[1] - y
        return (c * dx + s * dy) / r, (-s * dx + c * dy) / r

    clusters = sim.frontier_clusters()
    order = sorted(range(len(clusters)), key=lambda i: (math.hypot(clusters[i]["goal"][0] - x, clusters[i]["goal"][1] - y), i))
    table = np.zeros((k, 8), np.float64)
    for row, i in enumerate(order[:k]):
        cl = clusters[i]
        g = to_robot(cl["goal"])
        m = to_robot(cl["centroid"])
        d = math.hypot(cl["goal"][0] - x, cl["goal"][1] - y)
        table[row] = [1.0, g[0], g[1], d / r, cl["length"] / r, cl["gain"] / (math.pi * r * r), m[0], m[1]]
    return np.clip(table, -100, 100)


@pytest.mark.parametrize("name", SCENARIOS)
def test_frontier_table(name: str) -> None:
    env = small_env(name, observation={"max_frontiers": 4})
    env.action_space.seed(1)
    obs, _ = env.reset(seed=1)
    saw_full = False
    for _ in range(40):
        table = obs["frontiers"]
        assert table.shape == (4, 8) and table.dtype == np.float32
        np.testing.assert_allclose(table, _expected_frontier_table(env), atol=1e-5)
        valid = table[:, 0]
        n = int(valid.sum())
        assert n == min(4, len(env.frontier_clusters()))
        assert np.all(valid[:n] == 1) and np.all(table[n:] == 0)
        assert np.all(np.diff(table[:n, 3]) >= 0), "nearest first"
        saw_full |= n == 4
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break


def _row_goals(env) -> list[tuple[float, float]]:
    """World goals of the frontier table's rows, nearest first (as the table orders them)."""
    sim = env.sim
    k = effective_config(env)["observation"]["max_frontiers"]
    x, y, _ = sim.poses()[0]
    clusters = sim.frontier_clusters()
    order = sorted(range(len(clusters)), key=lambda i: (math.hypot(clusters[i]["goal"][0] - x, clusters[i]["goal"][1] - y), i))
    return [tuple(clusters[i]["goal"]) for i in order[:k]]


@pytest.mark.parametrize("name", ["office", "cave"])
def test_the_previous_goal_column_marks_the_row_chosen_last(name: str) -> None:
    env = small_env(name, "frontier", observation={"max_frontiers": 6, "previous_goal": True})
    assert env.observation_space["frontiers"].shape == (6, 9)
    obs, _ = env.reset(seed=3)
    assert not obs["frontiers"][:, 8].any(), "no choice before the first step"
    rng = np.random.default_rng(0)
    marked_steps = 0
    for t in range(60):
        np.testing.assert_allclose(obs["frontiers"][:, :8], _expected_frontier_table(env), atol=1e-5)
        valid = np.flatnonzero(env.action_masks())
        # Mostly keep the row chosen last (as a policy that settled would), sometimes switch.
        previous = np.flatnonzero(obs["frontiers"][:, 8])
        row = int(previous[0]) if len(previous) and rng.random() < 0.8 else int(rng.choice(valid))
        chosen = _row_goals(env)[row]
        obs, _, terminated, truncated, _ = env.step(row)
        if terminated or truncated:  # small worlds end soon: go on in the next one
            obs, _ = env.reset(seed=100 + t)
            assert not obs["frontiers"][:, 8].any(), f"{name} step {t}: a choice marked after reset"
            continue
        column = obs["frontiers"][:, 8]
        near = [(math.hypot(g[0] - chosen[0], g[1] - chosen[1]), r) for r, g in enumerate(_row_goals(env))]
        near = [(d, r) for d, r in near if d <= 1.0]
        expected = np.zeros(6, np.float32)
        if near:
            expected[min(near)[1]] = 1.0
        np.testing.assert_array_equal(column, expected, err_msg=f"{name} step {t}: row {row} was chosen")
        marked_steps += int(column.any())
    assert marked_steps >= 20, f"{name}: the chosen goal was marked on only {marked_steps} steps"


def test_the_previous_goal_column_needs_the_frontier_mode() -> None:
    with pytest.raises(frontier_gym.ConfigError, match="observation.previous_goal"):
        frontier_gym.make("office", observation={"previous_goal": True})


@pytest.mark.parametrize("mode", ["velocity", "discrete"])
def test_state_vector(mode: str) -> None:
    env = small_env("office", mode, episode={"max_steps": 500})
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    sim = env.sim
    h, w = sim.shape
    extent = (w * sim.resolution, h * sim.resolution)
    discrete = [(1.0, 0.0), (0.5, 1.0), (0.5, -1.0), (0.0, 1.0), (0.0, -1.0)]
    assert obs["state"][2:4].tolist() == [0.0, 0.0]  # no command yet
    for t in range(1, 40):
        action = env.action_space.sample()
        if mode == "velocity":
            action = action * 1.5  # some values out of range: clipped to [-1, 1]
        obs, _, terminated, truncated, info = env.step(action)
        st = obs["state"]
        assert st.shape == (8,) and st.dtype == np.float32
        x, y, theta = sim.poses()[0]
        cmd = np.clip(action, -1, 1) if mode == "velocity" else discrete[int(action)]
        np.testing.assert_allclose(st[:4], [math.cos(theta), math.sin(theta), *cmd], atol=1e-6)
        np.testing.assert_allclose(st[4:6], [x / extent[0] * 2 - 1, y / extent[1] * 2 - 1], atol=1e-6)
        assert st[6] == float(info["collisions"] > 0)
        assert st[7] == pytest.approx(t / 500)
        assert not (terminated or truncated)


def test_discrete_primitives_move_as_named() -> None:
    names = frontier_gym.make("office", action={"mode": "discrete"}).sim.discrete_actions
    assert names == ("forward", "forward_left", "forward_right", "turn_left", "turn_right")
    results = {}
    for i, name in enumerate(names):
        env = frontier_gym.make("office", action={"mode": "discrete"}, lidar={"beams": 30})
        env.reset(seed=4)
        x0, y0, t0 = env.robot_pose()
        env.step(i)
        x1, y1, t1 = env.robot_pose()
        dtheta = (t1 - t0 + math.pi) % (2 * math.pi) - math.pi
        forward = (x1 - x0) * math.cos(t0) + (y1 - y0) * math.sin(t0)
        results[name] = (forward, dtheta)
    assert results["forward"][0] > 0.01 and abs(results["forward"][1]) < 1e-3
    assert results["forward_left"][0] > 0.005 and results["forward_left"][1] > 0.05
    assert results["forward_right"][0] > 0.005 and results["forward_right"][1] < -0.05
    assert abs(results["turn_left"][0]) < 1e-3 and results["turn_left"][1] > 0.05
    assert abs(results["turn_right"][0]) < 1e-3 and results["turn_right"][1] < -0.05


def test_velocity_command_scale() -> None:
    """Full forward speed in free space moves max_linear_speed · dt per step."""
    env = frontier_gym.make("open_field", world={"open_field": {"obstacles": 0}}, lidar={"beams": 30})
    env.reset(seed=0)
    cfg = effective_config(env)
    v, dt = cfg["robot"]["max_linear_speed"], cfg["episode"]["dt"]
    x0, y0, t0 = env.robot_pose()
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([1.0, 0.0]))
    x1, y1, t1 = env.robot_pose()
    assert info["collisions"] == 0
    assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(5 * v * dt, rel=0.05)
    assert info["path_length"] == pytest.approx(5 * v * dt, rel=0.05)
    assert abs(t1 - t0) < 1e-3
    w = cfg["robot"]["max_angular_speed"]
    env.step(np.array([0.0, 1.0]))
    t2 = env.robot_pose()[2]
    assert ((t2 - t1 + math.pi) % (2 * math.pi) - math.pi) == pytest.approx(w * dt, rel=0.05)


# --- the layout specification ---------------------------------------------------------------


def _stub_step_info() -> dict[str, str]:
    """``_StepInfo``'s fields in the stub: name → annotation."""
    import ast
    from pathlib import Path

    stub = Path(frontier_gym.__file__).with_name("_core.pyi")
    tree = ast.parse(stub.read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "_StepInfo")
    return {
        n.target.id: ast.unparse(n.annotation)
        for n in cls.body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
    }


def test_the_stub_step_info_matches_the_layout() -> None:
    """``_StepInfo`` declares exactly the layout's info fields, in order, with their Python
    types; step-only fields (and only they) are ``NotRequired``."""
    sim = frontier_gym._core.Simulator("office")
    fields = [f for f in sim.layout() if f["kind"] == "info"]
    stub = _stub_step_info()
    assert list(stub) == [f["name"] for f in fields]
    for f in fields:
        base = "list[float]" if f["per_robot"] else {"float64": "float", "int64": "int"}[f["dtype"]]
        want = f"NotRequired[{base}]" if f["step_only"] else base
        assert stub[f["name"]] == want, f["name"]
    assert [f["name"] for f in frontier_gym._core.info_fields()] == list(stub)


def test_layout_shapes_follow_the_configuration() -> None:
    sim = frontier_gym._core.Simulator(
        "hotel", {"observation": {"crop_size": 24, "global_size": 32, "max_frontiers": 6}}
    )
    layout = {f["name"]: f for f in sim.layout()}
    assert layout["map"]["shape"] == (5, 24, 24)
    assert layout["global_map"]["shape"] == (5, 32, 32)
    assert layout["frontiers"]["shape"] == (6, 8)
    assert layout["robot_gains"]["shape"] == (2,) and layout["robot_gains"]["per_robot"]
    assert layout["step"]["shape"] == () and layout["step"]["dtype"] == "int64"
    assert all(f["doc"] and f["low"] <= f["high"] for f in layout.values())


def test_observation_spaces_are_built_from_the_layout() -> None:
    env = frontier_gym.make("office")
    layout = [f for f in env.unwrapped.sim.layout() if f["kind"] == "observation"]
    assert set(env.observation_space.spaces) == {f["name"] for f in layout}  # Dict sorts keys
    for f in layout:
        box = env.observation_space[f["name"]]
        assert box.dtype == np.dtype(f["dtype"]) and box.shape == f["shape"]
        assert float(box.low.min()) == f["low"] and float(box.high.max()) == f["high"]
    # The frontier features are clipped to the bound the space declares.
    assert env.observation_space["frontiers"].high.max() == 100.0


@pytest.mark.parametrize(("mode", "space"), [("velocity", "Box"), ("waypoint", "Box"), ("discrete", "Discrete"),
                                           ("frontier", "Discrete")])
def test_action_spaces_are_built_from_the_layout(mode: str, space: str) -> None:
    env = frontier_gym.make("office", action={"mode": mode}, observation={"max_frontiers": 12})
    layout = env.unwrapped.sim.layout()
    action = layout[0]
    assert action["kind"] == "action" and [f["kind"] for f in layout].count("action") == 1
    assert type(env.action_space).__name__ == space
    if space == "Discrete":
        assert action["dtype"] == "int64" and env.action_space.n == int(action["high"]) + 1
        assert env.action_space.n == (12 if mode == "frontier" else len(env.unwrapped.sim.discrete_actions))
    else:
        assert env.action_space.shape == action["shape"] == (2,) and env.action_space.dtype == np.float32
        assert (env.action_space.low == -1.0).all() and (env.action_space.high == 1.0).all()
    # The vector env and the PettingZoo env read the same entry.
    from frontier_gym.envs.vector import ExploreVectorEnv

    assert ExploreVectorEnv(2, "office", action={"mode": mode}, observation={"max_frontiers": 12}).single_action_space == env.action_space


def test_single_env_info_has_every_layout_field() -> None:
    env = frontier_gym.make("office")
    _, info = env.reset(seed=0)
    fields = [f for f in env.unwrapped.sim.layout() if f["kind"] == "info"]
    assert set(info) == {f["name"] for f in fields if not f["step_only"]}
    *_, info = env.step(env.action_space.sample())
    assert list(info) == [f["name"] for f in fields]
    for f in fields:
        v = info[f["name"]]
        if f["per_robot"]:
            # float64 arrays, one value per robot (stacked by SyncVectorEnv as the vector env's rows)
            assert isinstance(v, np.ndarray) and v.shape == (1,) and v.dtype == np.float64, f["name"]
        else:
            assert isinstance(v, int if f["dtype"] == "int64" else float), f["name"]
            assert f["low"] <= v <= f["high"], f["name"]
    assert info["merged_cells"] == 0  # one robot, one map: nothing to merge


def test_the_teammate_goals_column_measures_how_near_each_row_is_to_the_others_goals() -> None:
    pytest.importorskip("pettingzoo")
    env = frontier_gym.parallel_env("hotel", robots=2, action={"mode": "frontier"}, episode={"max_steps": 200},
                                    observation={"max_frontiers": 6, "previous_goal": True, "teammate_goals": True})
    assert env.observation_space("robot_0")["frontiers"].shape == (6, 10)
    obs, _ = env.reset(seed=4)
    for a in env.agents:
        assert not obs[a]["frontiers"][:, 9].any(), "no teammate goal before the first step"
    sim = env.sim
    lidar_range = effective_config(env)["lidar"]["max_range"]
    rng = np.random.default_rng(1)
    checked = 0
    for t in range(40):
        clusters = sim.frontier_clusters()
        rows = {i: sim.frontier_rows(i) for i in range(2)}
        actions, goals = {}, {}
        for i, a in enumerate(env.agents):
            valid = np.flatnonzero(env.action_mask(a))
            actions[a] = int(rng.choice(valid))
            goals[i] = clusters[rows[i][actions[a]]]["goal"]
        obs, _, terms, truncs, _ = env.step(actions)
        if any(terms.values()) or any(truncs.values()):
            break
        clusters = sim.frontier_clusters()
        for i, a in enumerate(env.agents):
            other = goals[1 - i]
            expected = np.zeros(6, np.float32)
            for row, c in enumerate(sim.frontier_rows(i)[:6]):
                d = math.hypot(clusters[c]["goal"][0] - other[0], clusters[c]["goal"][1] - other[1])
                expected[row] = max(0.0, 1.0 - d / lidar_range)
            np.testing.assert_allclose(obs[a]["frontiers"][:, 9], expected, atol=1e-5,
                                       err_msg=f"step {t}: {a}'s column against its teammate's goal {other}")
            checked += int(expected.any())
    assert checked >= 20, f"a teammate's goal was near only {checked} times"


def test_the_teammate_goals_column_needs_the_frontier_mode() -> None:
    with pytest.raises(frontier_gym.ConfigError, match="observation.teammate_goals"):
        frontier_gym.make("office", observation={"teammate_goals": True})
