"""Exploration finishes (slow): the baselines end every test episode on every shipped scenario,
on generated floor plans (rotated rooms, thick slanted and staircase walls, slits, dead ends)
and on map files of a generated dataset (read back at 0.025, 0.05 and 0.1 m per cell) with the
explored threshold off (``explored_threshold = 0``) within the step budget, because no frontier
is left (``info["end_reason"]``), knowing at least 99 % of the explorable area, with collisions
in at most 3 % of the robot-steps.

Regression of frontier cells no scan can observe (an unknown wall cell touching the seen space
only at a corner) that kept episodes from ending and drew the agents to them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import frontier_gym
import realistic_maps
from frontier_gym.agents import FrontierTeam
from frontier_gym.datasets import generate_maps

BUDGET = 6000
FLOORPLAN = {"generator": "floorplan", "width": 24.0, "height": 18.0}

# (scenario, world overrides, seeds): big team worlds get fewer seeds to keep CI short.
WORLDS: list[tuple[str, dict[str, Any] | None, list[int]]] = [
    ("office", None, [0, 1, 2]),
    ("cave", None, [0, 1, 2]),
    ("open_field", None, [0, 1, 2]),
    ("floorplan", FLOORPLAN, [0, 1, 2]),
    ("hotel", None, [0, 1]),
    ("warehouse", None, [1]),
]
SINGLE_POLICIES = ["nearest_frontier", "utility:1", "utility:2", "nearest"]
TEAM_POLICIES = ["utility:1", "utility:2", "nearest"]
# Known to miss the budget, not yet fixed: none. (open_field seed 0 left a frontier deep in a
# wedge between a disc and the border wall, behind a 0.2 m slit into a pocket, which no robot
# of 0.3 m radius enters and no scan from outside observes; the scenario now closes gaps
# narrower than world.open_field.min_gap = 0.8 m.)
KNOWN: dict[tuple[str, int, str], str] = {}


def _cases() -> list[Any]:
    out = []
    for scenario, world, seeds in WORLDS:
        team = scenario in ("hotel", "warehouse")
        for policy in TEAM_POLICIES if team else SINGLE_POLICIES:
            for seed in seeds:
                marks = [pytest.mark.slow]
                if (scenario, seed, policy) in KNOWN:
                    marks.append(pytest.mark.xfail(reason=KNOWN[(scenario, seed, policy)], run=False))
                out.append(pytest.param(scenario, world, seed, policy, marks=marks, id=f"{scenario}-{seed}-{policy}"))
    return out


def _run(
    scenario: str, world: dict[str, Any] | None, seed: int, policy: str, options: dict[str, Any] | None = None
) -> dict[str, Any]:
    overrides: dict[str, Any] = {"episode": {"explored_threshold": 0.0, "max_steps": BUDGET}}
    base = scenario
    if world is not None:
        base, overrides["world"] = "office", world
    team = base in ("hotel", "warehouse")
    return realistic_maps.play_scenario(base, overrides, policy, seed, team, options)


def _check(where: str, r: dict[str, Any]) -> None:
    steps = r["steps"]
    assert r["terminated"], f"{where}: not terminated in {BUDGET} steps (explored {r['explored']:.4f})"
    assert r["end_reason"] == "no_frontier_left", f"{where}: ended by {r['end_reason']} at step {steps}"
    assert r["explored"] >= 0.99, f"{where}: ended at step {steps} with {r['explored']:.4f} known"
    assert r["collision_steps"] <= 0.03 * steps * r["robots"], f"{where}: {r['collision_steps']} collision steps in {steps}"


@pytest.mark.parametrize(("scenario", "world", "seed", "policy"), _cases())
def test_exploration_finishes(scenario: str, world: dict[str, Any] | None, seed: int, policy: str) -> None:
    _check(f"{scenario} seed {seed} {policy}", _run(scenario, world, seed, policy))


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The first 12 maps of ``frontier-gym maps --count 50 --seed 0`` (the set the README's table
    of generated maps uses): ROS map files the episodes read back and resample."""
    out = tmp_path_factory.mktemp("maps")
    generate_maps(out, count=12, seed=0)
    return out


# An office at 0.025 m (resampled to 0.05 m), a floor plan with staircase walls and dead ends at
# 0.05 m, an open field at 0.1 m (boxes and discs, gaps left open).
DATASET_MAPS = ["000_office.yaml", "011_floorplan.yaml", "010_open_field.yaml"]
# Known to miss the budget on map files, not yet fixed: none. (utility:2 on the open field,
# spawned at (15.6, 32.1) m in the largest region a robot fits in, left one cluster on the east
# face of a box in the 0.5 m gap between it and the border wall, 0.99998 explored at 6000
# steps; since the baselines look at goals no robot reaches from a block that sees them, and
# "no frontier left" counts only frontiers bordering the explorable area, it ends.)
KNOWN_MAPS: dict[tuple[str, str], str] = {
}


def _map_cases() -> list[Any]:
    out = []
    for name in DATASET_MAPS:
        for policy in SINGLE_POLICIES:
            marks = [pytest.mark.slow]
            if (name, policy) in KNOWN_MAPS:
                marks.append(pytest.mark.xfail(reason=KNOWN_MAPS[(name, policy)], run=False))
            out.append(pytest.param(name, policy, marks=marks, id=f"{name}-{policy}"))
    return out


@pytest.mark.parametrize(("name", "policy"), _map_cases())
def test_exploration_finishes_on_map_files(dataset: Path, name: str, policy: str) -> None:
    world = {"generator": "dataset", "map_dir": str(dataset)}
    _check(f"{name} {policy}", _run("office", world, 0, policy, {"map_file": str(dataset / name)}))


@pytest.mark.slow
def test_a_robot_wedged_beside_a_box_backs_out() -> None:
    """Regression: on ``open_field`` seed 0 the robot drove into the 0.4 m gap between a box and
    the east border wall, where no planning move led out, and turned in place against the walls,
    colliding on nearly every step (4674 collision steps in 8000 with this policy). It now heads for the nearest
    traversable block first. (The scenario now closes such gaps, ``min_gap``; this world keeps them.)"""
    overrides = {"episode": {"explored_threshold": 1.0, "max_steps": 5000}, "world": {"open_field": {"min_gap": 0.0}}}
    env = frontier_gym.make("open_field", **overrides)
    env.reset(seed=0)
    agent = FrontierTeam(env, choice="utility", n=1.0)
    for step in range(5000):  # noqa: B007 - read after the loop
        _, _, terminated, truncated, info = env.step(agent.act())
        if terminated or truncated:
            break
    assert info["total_collisions"] < 60, f"{int(info['total_collisions'])} collision steps in {step + 1}"
    assert info["explored_fraction"] >= 0.99, f"explored {info['explored_fraction']:.4f}"
