"""The safe-region frontier model from Python (``frontier={"model": "safe_region"}``): the grid is
exposed and lies inside the free space, the frontier table, frontier actions and the utility
baselines run on it, renders show it, and bad settings are one clear error."""

from __future__ import annotations

import numpy as np
import pytest

import frontier_gym
from frontier_gym import _core
from frontier_gym.core.rendering import LEGEND, annotated_frame
from frontier_gym.evaluation.evaluate import run_episode

SAFE = {"frontier": {"model": "safe_region", "safe_range": 2.0}}


def drive(sim: _core.Simulator, steps: int) -> None:
    for t in range(steps):
        sim.step(np.array([[0.8, np.sin(0.1 * t)]], dtype=np.float32))


def test_the_safe_region_is_free_space_seen_within_the_safe_range() -> None:
    sim = _core.Simulator("office", SAFE)
    sim.reset(0)
    drive(sim, 60)
    safe, states = sim.safe_region_states(), sim.cell_states()
    assert safe is not None and safe.shape == states.shape
    safe_free, free = safe == 1, states == 1
    assert not (safe_free & ~free).any(), "a safe cell that is not free on the map"
    assert 0 < safe_free.sum() < free.sum()
    # The frontier cells are the definition's on the safe grid: unknown there, next to safe free.
    cells = sim.frontier_cells()
    assert len(cells) > 0
    for ix, iy in cells[:: max(1, len(cells) // 50)]:
        assert safe[iy, ix] == 0
        neighbours = [safe[y, x] for x, y in ((ix - 1, iy), (ix + 1, iy), (ix, iy - 1), (ix, iy + 1))
                      if 0 <= x < safe.shape[1] and 0 <= y < safe.shape[0]]
        assert 1 in neighbours, f"frontier cell ({ix}, {iy}) has no safe free edge-neighbour"
    assert _core.Simulator("office").safe_region_states() is None
    assert (sim.frontier_model, _core.Simulator("office").frontier_model) == ("safe_region", "standard")


def test_the_model_changes_what_the_policy_sees_not_the_map_or_the_reward() -> None:
    a, b = _core.Simulator("office", SAFE), _core.Simulator("office")
    a.reset(1)
    b.reset(1)
    for t in range(80):
        action = np.array([[0.9, np.sin(0.07 * t)]], dtype=np.float32)
        ra, rb = a.step(action), b.step(action)
        assert ra[0] == rb[0], f"reward differs at step {t}"
    assert np.array_equal(a.cell_states(), b.cell_states())
    gains_safe = [c["gain"] for c in a.frontier_clusters()]
    gains_standard = [c["gain"] for c in b.frontier_clusters()]
    assert gains_safe != gains_standard
    # A(f) counts free space already seen beyond the safe region: at most the free area the map
    # holds outside the safe grid.
    free_beyond = np.count_nonzero((a.cell_states() == 1) & (a.safe_region_states() == 0)) * a.resolution**2
    assert 0.0 < max(gains_safe) <= free_beyond + 1e-9


def test_gymnasium_checks_and_frontier_actions_on_the_safe_model() -> None:
    from gymnasium.utils.env_checker import check_env

    env = frontier_gym.make("office", frontier={"model": "safe_region"}, action={"mode": "frontier"})
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=2)
    for _ in range(40):
        mask = env.unwrapped.action_masks()
        assert mask.any()
        obs, _, terminated, truncated, _ = env.step(int(np.flatnonzero(mask)[0]))
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            break
    rows = obs["frontiers"][obs["frontiers"][:, 0] > 0]
    assert len(rows) > 0 and (rows[:, 5] >= 0).all()


def test_the_utility_baseline_explores_the_hotel_with_either_model() -> None:
    explored = {}
    for model in ("standard", "safe_region"):
        runs = [run_episode("hotel", 2, "utility:n=2", seed, 300, frontier={"model": model}) for seed in (0, 1)]
        explored[model] = [r["explored_fraction"] for r in runs]
        again = run_episode("hotel", 2, "utility:n=2", 0, 300, frontier={"model": model})
        assert again["explored_fraction"] == runs[0]["explored_fraction"], f"{model}: same seed, another episode"
    random = [run_episode("hotel", 2, "random", seed, 300)["explored_fraction"] for seed in (0, 1)]
    for model, values in explored.items():
        assert min(values) > max(random), f"{model}: utility {values} vs random {random} at step 300"


def test_renders_show_the_safe_region_with_its_legend() -> None:
    sim = _core.Simulator("office", SAFE)
    sim.reset(0)
    drive(sim, 30)
    colour = np.array(LEGEND["safe region"], dtype=np.uint8)
    image = sim.render(show_scan=False)
    assert np.all(image == colour, axis=-1).sum() > 100
    plain = _core.Simulator("office")
    plain.reset(0)
    drive(plain, 30)
    assert np.all(plain.render(show_scan=False) == colour, axis=-1).sum() == 0
    # The legend names the safe region only where the image can show it (a swatch of its
    # colour beside the map's own pixels).
    def count(frame: np.ndarray) -> int:
        return int(np.all(frame == colour, axis=-1).sum())

    assert count(annotated_frame(sim)) > count(sim.render())
    assert count(annotated_frame(plain)) == 0


@pytest.mark.parametrize("overrides, field", [
    ({"frontier": {"model": "safe_region", "safe_range": 20.0}}, "frontier.safe_range"),
    ({"frontier": {"safe_range": 0.0}}, "frontier.safe_range"),
    ({"frontier": {"model": "safe"}}, "frontier.model"),
    ({"frontier": {"model": "safe_region"}, "robot": {"count": 2}, "map": {"sharing": "comm_range"}}, "frontier.model"),
])
def test_bad_safe_region_settings_name_the_field(overrides: dict, field: str) -> None:
    with pytest.raises(frontier_gym.ConfigError, match=field.replace(".", r"\.")):
        frontier_gym.make("office", **overrides)


def test_eval_runs_either_model_from_the_command_line(tmp_path, capsys) -> None:
    import json

    from frontier_gym import cli

    explored = {}
    for model in ("standard", "safe_region"):
        out = tmp_path / model
        extra = ["--safe-range", "2.5"] if model == "safe_region" else []
        code = cli.main(["eval", "--scenario", "hotel", "--agent", "utility:n=2", "--seeds", "0", "--steps", "120",
                         "--frontier-model", model, *extra, "--out", str(out), "--quiet"])
        assert code == 0, capsys.readouterr().err
        (run,) = json.loads((out / "runs.json").read_text())
        explored[model] = run["explored_fraction"]
    assert explored["standard"] != explored["safe_region"], explored


@pytest.mark.parametrize("argv, message", [
    (["--safe-range", "2"], "--safe-range needs --frontier-model safe_region"),
    (["--frontier-model", "standard", "--safe-range", "2"], "--safe-range needs --frontier-model safe_region"),
    (["--frontier-model", "safe_region", "--safe-range", "20"], "frontier.safe_range"),
])
def test_bad_frontier_flags_are_one_line_errors(argv: list[str], message: str, tmp_path, capsys) -> None:
    from frontier_gym import cli

    code = cli.main(["eval", "--agent", "nearest", "--seeds", "0", "--steps", "5", *argv, "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_every_robot_keeps_its_own_safe_grid_with_individual_maps() -> None:
    config = {**SAFE, "map": {"sharing": "individual"}, "robot": {"spawn": ["random", "random"]}}
    sim = _core.Simulator("hotel", config)
    sim.reset(3)
    for t in range(60):
        sim.step(np.array([[0.8, np.sin(0.1 * t)], [0.8, -np.sin(0.13 * t)]], dtype=np.float32))
    for robot, other in ((0, 1), (1, 0)):
        safe = sim.safe_region_states(robot)
        assert safe is not None
        # Each safe grid is cut from its own robot's scans: known there, not all known to the other.
        assert not ((safe != 0) & (sim.cell_states(robot) == 0)).any(), f"robot {robot}: safe cells it never saw"
        assert ((safe != 0) & (sim.cell_states(other) == 0)).any(), f"robot {robot}: its safe grid is the team's"
        cells = sim.frontier_cells(robot)
        assert len(cells) > 0 and (safe[cells[:, 1], cells[:, 0]] == 0).all(), f"robot {robot}"
        assert all(c["gain"] >= 0.0 for c in sim.frontier_clusters(robot))


def test_a_running_team_episode_always_shows_a_frontier(tmp_path) -> None:
    """Regression: four robots on a room with wedges (0.1 m cells) saw the last safe-region
    cluster through while the belief map kept a frontier of ``min_cluster_cells`` cells (one of
    four on the safe grid, below the size that counts): the table was empty, every robot idle,
    and the episode ran to its budget at 0.995 explored. The table now falls back to the
    belief's own clusters when the safe grid has none left."""
    import realistic_maps

    path = realistic_maps.write(tmp_path, "wedges", 0.1)
    env = frontier_gym.parallel_env(
        "office", episode={"explored_threshold": 0.0, "max_steps": 1500},
        world={"generator": "file", "map_file": str(path), "resolution": 0.1},
        robot={"count": 4}, frontier={"model": "safe_region"}, observation={"crop_resolution": 0.2})
    env.reset(seed=0)
    sim = env.sim
    team = frontier_gym.agents.FrontierTeam(env, choice="utility", n=1.0)
    step = 0
    while env.agents:
        _, _, _, _, infos = env.step(team.act())
        step += 1
        if env.agents:
            assert sim.frontier_clusters(), f"step {step}: the episode runs with an empty frontier table"
    info = infos["robot_0"]
    assert frontier_gym.END_REASONS[info["end_reason"]] == "no_frontier_left", f"ended by {info['end_reason']} at {step}"
    assert info["explored_fraction"] >= 0.99
