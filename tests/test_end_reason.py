"""Why an episode ended: ``info["end_reason"]`` (names in ``frontier_gym.END_REASONS``) in the
Gymnasium env, the vector env and the PettingZoo env; ``episode.explored_threshold = 0`` turns
the threshold off; eval and benchmark record the reason by name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import frontier_gym
from conftest import small_env, square_room, write_pgm, write_ros_yaml
from frontier_gym.envs.vector import ExploreVectorEnv

RUNNING, NO_FRONTIER_LEFT, EXPLORED_THRESHOLD, BUDGET = range(4)


def test_the_names_are_indexed_by_code() -> None:
    assert frontier_gym.END_REASONS == ("running", "no_frontier_left", "explored_threshold", "budget")
    assert frontier_gym._core.end_reasons() == list(frontier_gym.END_REASONS)
    (field,) = [f for f in frontier_gym._core.info_fields() if f["name"] == "end_reason"]
    assert (field["dtype"], field["shape"], field["low"], field["high"]) == ("int64", (), 0.0, 3.0)
    assert not field["step_only"] and not field["per_robot"]
    assert "no frontier left" in field["doc"].lower() and "END_REASONS" in field["doc"]
    assert "end_reason" in frontier_gym.ExploreEnv.__doc__


def _closed_room(tmp_path: Path) -> dict[str, Any]:
    """A closed 3.8 m room (a map file) with the robot at its centre, noise-free lidar."""
    write_pgm(tmp_path / "room.pgm", square_room(80, 4))
    write_ros_yaml(tmp_path / "room.yaml", "room.pgm")
    return {
        "world": {"generator": "file", "map_file": str(tmp_path / "room.yaml")},
        "robot": {"spawn": [[2.0, 2.0, 0.0]]},
        "lidar": {"noise_std": 0.0, "beams": 720, "max_range": 10.0},
    }


def _play(env: Any, seed: int, limit: int = 5000) -> list[int]:
    """The end reasons of every step of one episode (velocity actions from a seeded generator)."""
    rng = np.random.default_rng(seed)
    _, info = env.reset(seed=seed)
    assert info["end_reason"] == RUNNING
    reasons = []
    for _ in range(limit):
        _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        reasons.append(int(info["end_reason"]))
        assert terminated == (reasons[-1] in (NO_FRONTIER_LEFT, EXPLORED_THRESHOLD))
        assert truncated == (reasons[-1] == BUDGET)
        if terminated or truncated:
            return reasons
    raise AssertionError(f"no end in {limit} steps")


def test_a_closed_room_runs_out_of_frontiers(tmp_path: Path) -> None:
    env = frontier_gym.make("office", episode={"explored_threshold": 0.0}, **_closed_room(tmp_path))
    reasons = _play(env, 0)
    assert reasons[-1] == NO_FRONTIER_LEFT and set(reasons[:-1]) <= {RUNNING}


def test_no_frontier_left_wins_over_the_threshold_in_the_same_step(tmp_path: Path) -> None:
    # The room is known at the first step, far past 1 %: both conditions hold there.
    env = frontier_gym.make("office", episode={"explored_threshold": 0.01}, **_closed_room(tmp_path))
    assert _play(env, 0) == [NO_FRONTIER_LEFT]


def test_the_explored_threshold_ends_an_episode() -> None:
    env = small_env("office", episode={"explored_threshold": 0.3})
    reasons = _play(env, 1)
    assert reasons[-1] == EXPLORED_THRESHOLD
    assert env.unwrapped.sim.info()["explored_fraction"] >= 0.3


def test_the_budget_truncates() -> None:
    env = small_env("office", episode={"max_steps": 6, "explored_threshold": 0.0})
    assert _play(env, 2) == [RUNNING] * 5 + [BUDGET]


def test_a_threshold_of_zero_is_off_and_out_of_range_values_are_refused() -> None:
    # Neither the threshold nor the frontiers: only the budget ends it.
    env = small_env("office", episode={"max_steps": 80, "explored_threshold": 0.0, "end_without_frontiers": False})
    assert _play(env, 3) == [RUNNING] * 79 + [BUDGET]
    for bad in (-0.01, 1.5):
        with pytest.raises(frontier_gym.ConfigError, match=r"episode\.explored_threshold.*\[0, 1\]"):
            frontier_gym.validate_config("office", {"episode": {"explored_threshold": bad}})
    (row,) = [k for k in frontier_gym._core.config_schema() if k["path"] == "episode.explored_threshold"]
    assert row["range"] == "[0, 1]; 0 = off" and "0 turns it off" in row["doc"]


def test_the_same_seed_ends_the_same_way() -> None:
    for seed in range(3):
        a = _play(small_env("office", episode={"explored_threshold": 0.2, "max_steps": 300}), seed)
        b = _play(small_env("office", episode={"explored_threshold": 0.2, "max_steps": 300}), seed)
        assert a == b, seed


def test_the_vector_env_carries_the_reason_and_the_final_info() -> None:
    vec = ExploreVectorEnv(3, "office", autoreset_mode=AutoresetMode.SAME_STEP, world={"width": 8.0, "height": 8.0},
                           episode={"max_steps": 4})
    _, infos = vec.reset(seed=5)
    assert infos["end_reason"].dtype == np.int64 and (infos["end_reason"] == RUNNING).all()
    for t in range(1, 5):
        _, _, terminated, truncated, infos = vec.step(np.zeros((3, 2), np.float32))
        if t < 4:
            assert (infos["end_reason"] == RUNNING).all()
    assert truncated.all() and not terminated.any()
    # Same-step autoreset: the rows are the new episodes', the reason is in final_info.
    assert (infos["end_reason"] == RUNNING).all()
    assert (infos["final_info"]["end_reason"] == BUDGET).all() and infos["final_info"]["_end_reason"].all()
    vec.close()


def test_the_parallel_env_gives_every_robot_the_reason() -> None:
    env = frontier_gym.parallel_env("office", robots=2, world={"width": 8.0, "height": 8.0}, episode={"max_steps": 3})
    _, infos = env.reset(seed=1)
    assert all(i["end_reason"] == RUNNING for i in infos.values())
    for _ in range(3):
        actions = {a: np.zeros(2, np.float32) for a in env.agents}
        _, _, terms, truncs, infos = env.step(actions)
    assert all(truncs.values()) and not any(terms.values())
    assert [i["end_reason"] for i in infos.values()] == [BUDGET, BUDGET]


def test_eval_records_the_reason_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import csv
    import json

    from frontier_gym.evaluation import evaluate as ev

    runs = ev.evaluate("office", ["nearest"], [0, 1], steps=12, out=str(tmp_path), progress=False,
                       world={"width": 8.0, "height": 8.0})
    assert [r["end_reason"] for r in runs] == ["budget", "budget"]
    assert [r["end_reason"] for r in json.loads((tmp_path / "runs.json").read_text())] == ["budget", "budget"]
    rows = list(csv.DictReader((tmp_path / "runs.csv").open()))
    assert [r["end_reason"] for r in rows] == ["budget", "budget"]
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split()[-1] == "frontier/threshold/budget" and lines[2].split()[-1] == "0/0/2", lines
