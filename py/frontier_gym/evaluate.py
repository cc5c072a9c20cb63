"""Evaluation of baselines (and trained models) on the same worlds, seeds and metrics.

Run as ``frontier-gym eval``. Every agent runs every seed of the scenario; per run it records
the explored fraction after every step, the steps to 90 % and 95 %, the path length, the
collisions, and the decision and detector time per step. Results: a table (mean ± std over
seeds), per-run CSV and JSON, and a PNG of the coverage curves with their spread over seeds.
"""

from __future__ import annotations

import csv
import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np


ROOM_SHARE_STEP = 300
"""The step at which the room share of the explored area is also recorded (the balance of gain
against distance shows early, before everything is explored)."""


def _room_share(env: Any) -> float | None:
    """Share of the known free area lying in rooms (worlds with region labels, e.g. the hotel);
    the rest is corridors and lobby."""
    labels = env.sim.region_labels()
    if labels is None:
        return None
    known_free = env.sim.cell_states() == 1
    free_area = np.count_nonzero(known_free & (labels > 0))
    return float(np.count_nonzero(known_free & (labels == 3)) / free_area) if free_area else 0.0


def parse_agent(spec: str) -> tuple[str, dict[str, float]]:
    """``"utility:n=2"`` → ``("utility", {"n": 2.0})``; ``"model:path.zip"`` → a model file."""
    name, _, rest = spec.partition(":")
    if name == "model":
        if not rest:
            raise ValueError("model agents need a file: model:PATH.zip")
        return name, {"path": rest}  # type: ignore[dict-item]
    if name not in ("utility", "exponential", "nearest", "random"):
        raise ValueError(f"unknown agent {name!r}; allowed: utility[:n=N], exponential[:lam=L], nearest, random, model:PATH")
    params: dict[str, float] = {}
    for part in filter(None, rest.split(",")):
        key, _, value = part.partition("=")
        if key not in ("n", "lam", "seed", "on_arrival"):
            raise ValueError(f"unknown parameter {key!r} of agent {name!r}; allowed: n, lam, seed, on_arrival")
        params[key] = float(value)
    return name, params


def run_episode(scenario: str, robots: int, agent: str, seed: int, steps: int, **overrides: Any) -> dict[str, Any]:
    """One episode of ``agent`` (a spec, see :func:`parse_agent`); returns its metrics."""
    import frontier_gym
    from frontier_gym.agents import FrontierTeam

    name, params = parse_agent(agent)
    if name == "model":
        from frontier_gym.train import load_model, merged, model_policy

        # The environment the model was trained in (train.json), then the given overrides.
        model, trained_with = load_model(str(params["path"]))
        overrides = merged(trained_with, overrides)
    episode = {**overrides.pop("episode", {}), "max_steps": steps}
    if name == "model":
        env: Any = frontier_gym.make(scenario, info_timings=True, episode=episode, **overrides)
        obs, info = env.reset(seed=seed)
        decide = model_policy(model, env)
    else:
        env = frontier_gym.parallel_env(scenario, robots=robots, episode=episode, **overrides)
        policy = FrontierTeam(
            env,
            choice=name,
            n=params.get("n", 1.0),
            lam=params.get("lam", 0.5),
            seed=int(params.get("seed", seed)),
            reassign="on_arrival" if params.get("on_arrival", 0.0) else "every_step",
        )
        obs, infos = env.reset(seed=seed)
        info = infos["robot_0"]

        def decide(o: Any) -> Any:
            return policy.act(o)

    coverage = [info["explored_fraction"]]
    decision, detector = [], []
    done = False
    while not done:
        start = time.perf_counter()
        action = decide(obs)
        decision.append(time.perf_counter() - start)
        if name == "model":
            obs, _, terminated, truncated, info = env.step(action)
            detector.append(info["timings"]["frontier"])
        else:
            obs, _, terms, truncs, infos = env.step(action)
            info = infos["robot_0"]
            terminated, truncated = any(terms.values()), any(truncs.values())
            detector.append(env.sim.timings()["frontier"])
        coverage.append(info["explored_fraction"])
        done = terminated or truncated
        if len(coverage) - 1 == ROOM_SHARE_STEP:
            early_share = _room_share(env)
    if len(coverage) - 1 < ROOM_SHARE_STEP:
        early_share = _room_share(env)

    room_share = _room_share(env)

    def first(threshold: float) -> int | None:
        return next((t for t, c in enumerate(coverage) if c >= threshold), None)

    return {
        "agent": agent,
        "seed": seed,
        "steps": len(coverage) - 1,
        "explored_fraction": coverage[-1],
        "steps_to_90": first(0.9),
        "steps_to_95": first(0.95),
        "path_length_m": info["path_length"],
        "collisions": info["total_collisions"],
        "room_share": room_share,
        f"room_share_at_{ROOM_SHARE_STEP}": early_share,
        "decision_ms": 1e3 * statistics.median(decision) if decision else 0.0,
        "detector_ms": 1e3 * statistics.median(detector) if detector else 0.0,
        "coverage": coverage,
    }


def evaluate(
    scenario: str,
    agents: list[str],
    seeds: list[int],
    steps: int,
    robots: int = 2,
    out: str | None = None,
    progress: bool = True,
    **overrides: Any,
) -> list[dict[str, Any]]:
    """Every agent on every seed; prints the table, writes CSV/JSON/PNG into ``out``."""
    from tqdm import tqdm

    for a in agents:
        parse_agent(a)  # fail before running anything
    runs = []
    with tqdm(total=len(agents) * len(seeds), unit="run", desc="eval", disable=not progress) as bar:
        for agent in agents:
            for seed in seeds:
                runs.append(run_episode(scenario, robots, agent, seed, steps, **dict(overrides)))
                bar.update(1)
    _print_table(runs, scenario, robots, steps)
    if out:
        out_dir = Path(out)
        out_dir.mkdir(parents=True, exist_ok=True)
        fields = [k for k in runs[0] if k != "coverage"]
        with (out_dir / "runs.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            for r in runs:
                w.writerow({k: r[k] for k in fields})
        (out_dir / "runs.json").write_text(json.dumps(runs, indent=2))
        _plot(runs, out_dir / "coverage.png", scenario)
    return runs


def _mean_std(values: list[float]) -> str:
    if not values:
        return "-"
    m = statistics.fmean(values)
    s = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{m:.3g} ± {s:.2g}"


def _print_table(runs: list[dict[str, Any]], scenario: str, robots: int, steps: int) -> None:
    print(f"{scenario}, {robots} robot(s), {steps}-step budget; mean ± std over seeds")
    cols = ["explored", "to 90 %", "to 95 %", "path m", "collisions", f"rooms@{ROOM_SHARE_STEP}", "decide ms", "detect ms"]
    print(f"{'agent':<22}" + "".join(f"{c:>16}" for c in cols))
    for agent in dict.fromkeys(r["agent"] for r in runs):
        rs = [r for r in runs if r["agent"] == agent]
        reached = lambda k: [float(r[k]) for r in rs if r[k] is not None]  # noqa: E731
        cells = [
            _mean_std([r["explored_fraction"] for r in rs]),
            _mean_std(reached("steps_to_90")) + f" ({len(reached('steps_to_90'))}/{len(rs)})",
            _mean_std(reached("steps_to_95")) + f" ({len(reached('steps_to_95'))}/{len(rs)})",
            _mean_std([r["path_length_m"] for r in rs]),
            _mean_std([float(r["collisions"]) for r in rs]),
            _mean_std([r[f"room_share_at_{ROOM_SHARE_STEP}"] for r in rs if r["room_share"] is not None]),
            _mean_std([r["decision_ms"] for r in rs]),
            _mean_std([r["detector_ms"] for r in rs]),
        ]
        print(f"{agent:<22}" + "".join(f"{c:>16}" for c in cells))


def _plot(runs: list[dict[str, Any]], path: Path, scenario: str) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for agent in dict.fromkeys(r["agent"] for r in runs):
        curves = [r["coverage"] for r in runs if r["agent"] == agent]
        n = max(len(c) for c in curves)
        padded = np.array([c + [c[-1]] * (n - len(c)) for c in curves])
        mean = padded.mean(axis=0)
        ax.plot(mean, label=agent)
        ax.fill_between(np.arange(n), padded.min(axis=0), padded.max(axis=0), alpha=0.2)
    ax.set_xlabel("step")
    ax.set_ylabel("explored fraction")
    ax.set_title(f"Coverage on {scenario} (mean, min–max over seeds)")
    ax.set_ylim(0, 1)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
