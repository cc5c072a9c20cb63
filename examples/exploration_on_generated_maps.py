"""Steps to 99 % and wall time per episode on the test split of a generated map set.

    frontier-gym maps --out maps --count 50 --seed 0
    python examples/exploration_on_generated_maps.py maps

Each test-split map is played once (seed 0) by NearestFrontier and by FrontierTeam (utility
n = 1, utility n = 2, nearest) with one robot of the ``office`` scenario,
``explored_threshold = 1.0`` and a budget of 12000 steps (the largest test map, a warehouse
floor built for four robots, takes one robot up to ~9800); one JSON line per episode, then a
summary per policy.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import frontier_gym
from frontier_gym.agents import NearestFrontier
from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent

BUDGET = 12000
# NearestFrontier, then FrontierTeam baselines as `frontier-gym eval` names them.
POLICIES = ("nearest_frontier", "utility:n=1", "utility:n=2", "nearest")


def main(root: Path) -> None:
    manifest = json.loads((root / "manifest.json").read_text())
    rows = []
    for m in (m for m in manifest["maps"] if m["split"] == "test"):
        for policy in POLICIES:
            env = frontier_gym.make(
                "office",
                world={"generator": "dataset", "map_dir": str(root), "split": "test"},
                episode={"explored_threshold": 1.0, "max_steps": BUDGET},
            )
            env.reset(seed=0, options={"map_file": str(root / m["file"])})
            agent: Any = NearestFrontier(env) if policy == "nearest_frontier" else baseline_agent(env, *parse_agent(policy))
            start, steps, to_99 = time.perf_counter(), 0, None
            while True:
                _, _, terminated, truncated, info = env.step(agent.act())
                steps += 1
                if to_99 is None and info["explored_fraction"] >= 0.99:
                    to_99 = steps
                if terminated or truncated:
                    break
            rows.append(
                {
                    "map": m["file"],
                    "style": m["style"],
                    "cells": m["width_cells"] * m["height_cells"],
                    "policy": policy,
                    "steps": steps,
                    "terminated": terminated,
                    "steps_to_99": to_99,
                    "explored": round(float(info["explored_fraction"]), 4),
                    "collisions": int(info["total_collisions"]),
                    "given_up": agent.given_up(),
                    "seconds": round(time.perf_counter() - start, 2),
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    for policy in POLICIES:
        runs = [r for r in rows if r["policy"] == policy]
        reached = [r["steps_to_99"] for r in runs if r["steps_to_99"] is not None]
        print(
            f"{policy}: {len(reached)} of {len(runs)} maps reach 99 %, "
            f"{sum(r['terminated'] for r in runs)} end with no frontier left, median steps to 99 % "
            f"{statistics.median(reached) if reached else '-'}, median wall time "
            f"{statistics.median(r['seconds'] for r in runs):.1f} s per episode"
        )


if __name__ == "__main__":
    main(Path(sys.argv[1]))
