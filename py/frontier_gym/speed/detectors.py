"""Detector benchmark: the same trajectories replayed through every frontier detector.

Run as ``frontier-gym bench detectors``. For each map size (square ``office``-style worlds of
rooms and corridors at 0.05 m, from 256² to 4096² cells; 4000² = the L case of 200 × 200 m with
``--large``) one trajectory is recorded with the nearest-frontier baseline and then replayed,
action for action, with each backend. Replays are checked to agree (frontier cells compared
every ``check_every`` steps, rewards every step) and timed with the simulator's own per-stage
clock. Per backend and size it reports the mean and median detector time per step, the time
per *map event* (a step whose scans changed the map, the unit the paper accumulates over), and
the ratio of the median to ``naive``'s.
"""

from __future__ import annotations

import json
import statistics
from typing import Any

import numpy as np

from frontier_gym.core.spec import shown

RESOLUTION = 0.05
DEFAULT_SIZES = (256, 512, 1024, 2048, 4096)
L_CASE = 4000


def _overrides(cells: int, steps: int, detector: str) -> dict[str, Any]:
    side = cells * RESOLUTION
    return {
        "world": {"width": side, "height": side, "resolution": RESOLUTION, "seed": 1},
        # Every backend runs the whole trajectory: no ending on "no frontier left", which an
        # inexact backend could reach earlier than the others.
        "episode": {"max_steps": steps + 1, "explored_threshold": 1.0, "end_without_frontiers": False},
        "frontier": {"detector": detector},
    }


def record_trajectory(cells: int, steps: int, seed: int = 0) -> list[np.ndarray]:
    """Actions of the nearest-frontier baseline on a ``cells``² world (replayed open loop)."""
    import frontier_gym
    from frontier_gym.agents import NearestFrontier

    env = frontier_gym.make("office", **_overrides(cells, steps, "local"))
    policy = NearestFrontier(env)
    obs, _ = env.reset(seed=seed)
    actions = []
    for _ in range(steps):
        a = np.asarray(policy.act(obs), dtype=np.float32)
        actions.append(a)
        obs, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            break
    return actions


def replay(cells: int, actions: list[np.ndarray], detector: str, check_every: int, seed: int = 0) -> dict[str, Any]:
    """Replay ``actions`` with ``detector``; per-step detector times and check-point cell sets."""
    import frontier_gym

    env = frontier_gym.make("office", info_timings=True, **_overrides(cells, len(actions), detector))
    env.reset(seed=seed)
    times, events, rewards, checks = [], [], [], []
    for t, a in enumerate(actions):
        _, reward, terminated, truncated, info = env.step(a)
        times.append(info["timings"]["frontier"])
        events.append(info["changed_cells"] > 0)
        rewards.append(reward)
        if (t + 1) % check_every == 0 or t + 1 == len(actions) or terminated or truncated:
            checks.append(env.frontier_cells().tobytes())
        if terminated or truncated:
            break
    return {
        "times": times,
        "events": events,
        "rewards": rewards,
        "checks": checks,
        "explored_fraction": info["explored_fraction"] if actions else 0.0,
    }


def run_detector_benchmark(
    sizes: tuple[int, ...] = DEFAULT_SIZES,
    steps: int = 150,
    detectors: list[str] | None = None,
    large: bool = False,
    check_every: int = 10,
    json_path: str | None = None,
    plot_path: str | None = None,
) -> list[dict[str, Any]]:
    """Benchmark every detector on every size; print a table, optionally write JSON and a plot."""
    import frontier_gym

    names = detectors or frontier_gym.frontier_detectors()
    unknown = sorted(set(names) - set(frontier_gym.frontier_detectors()))
    if unknown:
        raise ValueError(f"unknown detector(s) {unknown}; available: {frontier_gym.frontier_detectors()}")
    sizes = tuple(sizes) + ((L_CASE,) if large and L_CASE not in sizes else ())
    rows: list[dict[str, Any]] = []
    for cells in sizes:
        actions = record_trajectory(cells, steps)
        runs = {d: replay(cells, actions, d, check_every) for d in names}
        exact = set(frontier_gym.frontier_detectors(exact_only=True))
        ref_name = next((d for d in names if d in exact), None)
        reference = runs[ref_name] if ref_name else None
        for d, r in runs.items():
            if reference is None:
                r["precision"] = r["recall"] = None
                continue
            if d in exact and (r["checks"] != reference["checks"] or r["rewards"] != reference["rewards"]):
                raise RuntimeError(f"detector {shown(d)} disagrees with {shown(ref_name)} on the {cells}² map")
            r["precision"], r["recall"] = _precision_recall(r["checks"], reference["checks"])
        naive_median = statistics.median(runs["naive"]["times"]) if "naive" in runs else None
        for d, r in runs.items():
            n_events = max(1, sum(r["events"]))
            median = statistics.median(r["times"])
            rows.append(
                {
                    "cells": cells * cells,
                    "side": cells,
                    "detector": d,
                    "steps": len(actions),
                    "map_events": sum(r["events"]),
                    "explored_fraction": r["explored_fraction"],
                    "mean_ms": 1e3 * statistics.fmean(r["times"]),
                    "median_ms": 1e3 * median,
                    "per_event_ms": 1e3 * sum(t for t, e in zip(r["times"], r["events"]) if e) / n_events,
                    "speedup_vs_naive": (naive_median / median) if naive_median and median > 0 else None,
                    "exact": d in exact,
                    "precision": r["precision"],
                    "recall": r["recall"],
                }
            )
    _print_table(rows)
    if json_path:
        with open(json_path, "w") as f:
            json.dump(rows, f, indent=2)
    if plot_path:
        _plot(rows, plot_path)
    return rows


def _precision_recall(checks: list[bytes], reference: list[bytes]) -> tuple[float, float]:
    """Cell-set precision and recall over all check points, against the exact reference."""
    found = truth = hits = 0
    for got, want in zip(checks, reference):
        g = {tuple(c) for c in np.frombuffer(got, dtype=np.int64).reshape(-1, 2)}
        w = {tuple(c) for c in np.frombuffer(want, dtype=np.int64).reshape(-1, 2)}
        found, truth, hits = found + len(g), truth + len(w), hits + len(g & w)
    return (hits / found if found else 1.0), (hits / truth if truth else 1.0)


def _print_table(rows: list[dict[str, Any]]) -> None:
    print("detector time per step (ms); identical trajectories per size; exact backends agree")
    print(
        f"{'map':>11}{'detector':>11}{'steps':>7}{'explored':>10}{'mean':>10}{'median':>10}{'/event':>10}"
        f"{'× naive':>9}{'precision':>11}{'recall':>8}"
    )
    for r in rows:
        speed = f"{r['speedup_vs_naive']:.1f}" if r["speedup_vs_naive"] else "-"
        pr = (f"{r['precision']:.3f}", f"{r['recall']:.3f}") if r["precision"] is not None else ("-", "-")
        print(
            f"{r['side']:>6}²{'':4}{r['detector']:>11}{r['steps']:>7}{r['explored_fraction']:>10.1%}"
            f"{r['mean_ms']:>10.3f}{r['median_ms']:>10.3f}{r['per_event_ms']:>10.3f}{speed:>9}{pr[0]:>11}{pr[1]:>8}"
        )


def _plot(rows: list[dict[str, Any]], path: str) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # the plot is optional; the table and JSON are not
        raise RuntimeError("the plot needs matplotlib: pip install 'frontier-gym[plot]'") from e
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for d in dict.fromkeys(r["detector"] for r in rows):
        pts = [(r["cells"], r["median_ms"]) for r in rows if r["detector"] == d]
        ax.plot([p[0] for p in pts], [max(p[1], 1e-4) for p in pts], marker="o", label=d)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("map cells")
    ax.set_ylabel("median detector time per step (ms)")
    ax.set_title("Frontier detection time vs map size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
