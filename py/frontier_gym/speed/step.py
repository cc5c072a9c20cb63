"""Step benchmark: Python ``env.step`` against the Rust step and its stages.

Run as ``frontier-gym bench``. For each scenario it replays a fixed driving pattern and reports
medians over repeats of: steps/s of ``env.step`` (Python, observation included), the Rust step
time and each stage's time (from ``info["timings"]``), and their ratios, all from the same run.
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import numpy as np

from frontier_gym.core.notices import aligned

STAGES = ("navigation", "physics", "lidar", "coverage", "frontier", "clusters", "total")


def _pattern(t: int) -> np.ndarray:
    return np.array([0.9, np.sin(0.07 * t)], dtype=np.float32)


def measure(config: str, steps: int, seed: int = 0, **overrides: Any) -> dict[str, Any]:
    """One run of ``steps`` steps (resetting when an episode ends); times in seconds."""
    import frontier_gym

    env = frontier_gym.make(config, info_timings=True, **overrides)
    env.reset(seed=seed)
    stage_samples: dict[str, list[float]] = {s: [] for s in STAGES}
    python_samples: list[float] = []
    done = False
    for t in range(steps):
        if done:
            env.reset(seed=seed + t)
        action = _pattern(t)
        start = time.perf_counter()
        _, _, terminated, truncated, info = env.step(action)
        python_samples.append(time.perf_counter() - start)
        for s in STAGES:
            stage_samples[s].append(info["timings"][s])
        done = terminated or truncated
    h, w = env.sim.shape
    return {
        "scenario": env.sim.name,
        "cells": h * w,
        "resolution": env.sim.resolution,
        "detector": env.sim.detector,
        "python_step": statistics.median(python_samples),
        **{f"rust_{s}": statistics.median(v) for s, v in stage_samples.items()},
    }


def run_step_benchmark(
    scenarios: list[str],
    steps: int = 300,
    repeats: int = 5,
    json_path: str | None = None,
    safe_region: bool = False,
) -> list[dict[str, Any]]:
    """Measure each scenario (and the office at 4× the area) and print one table. With
    ``safe_region``, each scenario also with ``frontier.model = "safe_region"``, and the ratio
    of its Rust step to the standard model's. Repeats are interleaved over the cases, so every
    case sees the same machine load."""
    cases: list[tuple[str, str, dict[str, Any]]] = []
    for s in scenarios:
        cases.append((s, s, {}))
        if safe_region:
            cases.append((f"{s} safe", s, {"frontier": {"model": "safe_region"}}))
        if s == "office":
            cases.append(("office 4x", "office", {"world": {"width": 40.0, "height": 40.0}}))
    all_runs: list[list[dict[str, Any]]] = [[] for _ in cases]
    for rep in range(repeats):
        for k, (_, config, overrides) in enumerate(cases):
            all_runs[k].append(measure(config, steps, seed=rep, **overrides))
    results = []
    for (label, _, overrides), runs in zip(cases, all_runs):
        row: dict[str, Any] = {"case": label, **{k: runs[0][k] for k in ("scenario", "cells", "resolution", "detector")}}
        row["frontier_model"] = overrides.get("frontier", {}).get("model", "standard")
        for key in runs[0]:
            if key.startswith(("python_", "rust_")):
                row[key] = statistics.median(r[key] for r in runs)
        row["steps_per_second"] = 1.0 / row["python_step"]
        row["python_overhead"] = (row["python_step"] - row["rust_total"]) / row["python_step"]
        results.append(row)

    header = ["case", "cells", "detector", "env.step", "rust step", "py share", *STAGES[:-1]]
    rows = [
        [r["case"], str(r["cells"]), r["detector"], f"{1e3 * r['python_step']:.3f}", f"{1e3 * r['rust_total']:.3f}",
         f"{r['python_overhead']:.1%}", *(f"{1e3 * r['rust_' + s]:.3f}" for s in STAGES[:-1])]
        for r in results
    ]
    print(f"median of {repeats} runs × {steps} steps; times in ms")
    print("\n".join(aligned(header, rows)))
    by_case = {r["case"]: r for r in results}
    for s in scenarios if safe_region else []:
        ratio = by_case[f"{s} safe"]["rust_total"] / by_case[s]["rust_total"]
        by_case[f"{s} safe"]["ratio_to_standard"] = ratio
        print(f"{s}: the safe-region model's Rust step is {ratio:.2f} × the standard model's (same run)")
    if json_path:
        with open(json_path, "w") as f:
            json.dump(results, f, indent=2)
    return results
