"""Does the exponent n of U = A/dⁿ send robots into rooms? (Visser & Slamet, §1.3)

The seed paper reports that with a small n two robots in the Hotel Arena "have a tendency to
stay in the corridors", and that a larger n "can be used to direct the robots into the rooms".
This experiment repeats that comparison on the `hotel` scenario: two robots, the utility
baseline of Algorithm 1 re-assigned on every step, n in {0.5, 1, 2, 3, 4}, several seeds (each
seed is another hotel: rooms, doors and corridor lengths vary), from the paper's two starts:
the lobby (the scenario's spawn) and the far north-east end of the corridors; and with both
frontier models: `standard` (A(f) = unknown area within the lidar range of the goal) and the
paper's `safe_region` (frontiers on the boundary of the region seen within `frontier.safe_range`,
A(f) = free space already seen beyond it).

Measured: the share of the explored free area that lies in rooms after 200, 400 and 600 steps,
and the explored fraction. Prints a table (mean ± standard error over seeds), and writes
`room_share_vs_n.json` and, with matplotlib, `room_share_vs_n.png` into --out.

    python examples/room_share_vs_n.py --seeds 0 1 2 3 4 5 --out runs/room_share
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import frontier_gym
from frontier_gym.agents import FrontierTeam

EXPONENTS = (0.5, 1.0, 2.0, 3.0, 4.0)
CHECKPOINTS = (200, 400, 600)
ROOM, CORRIDOR = 3, 2


def north_east_spawn(seed: int) -> list[list[float]]:
    """Two poses at the north-east end of the corridors of the hotel of `seed`, facing west:
    the corridor cell with the largest x + y that has 0.5 m of free space around it."""
    probe = frontier_gym.parallel_env("hotel")
    probe.reset(seed=seed)
    sim = probe.sim
    labels, truth = sim.region_labels(), sim.ground_truth()
    res, (ox, oy) = sim.resolution, sim.origin
    k = int(round(0.5 / res))
    best = None
    for iy, ix in zip(*np.nonzero(labels == CORRIDOR)):
        if best is not None and ix + iy <= best[0] + best[1]:
            continue
        window = truth[max(iy - k, 0) : iy + k + 1, max(ix - k, 0) : ix + k + 1]
        west = truth[max(iy - k, 0) : iy + k + 1, max(ix - 3 * k, 0) : ix + 1]
        if not window.any() and not west.any():
            best = (ix, iy)
    assert best is not None, "no corridor cell with clearance"
    x, y = ox + (best[0] + 0.5) * res, oy + (best[1] + 0.5) * res
    return [[x, y, np.pi], [x - 1.0, y, np.pi]]


def room_share(sim) -> float:
    """Share of the known free area (cells the belief holds free) lying in rooms."""
    free = sim.cell_states() == 1
    labels = sim.region_labels()
    known = np.count_nonzero(free & (labels > 0))
    return float(np.count_nonzero(free & (labels == ROOM)) / known) if known else 0.0


MODELS = ("standard", "safe_region")


def run(n: float, seed: int, spawn: list[list[float]] | None, model: str = "standard") -> dict[str, list[float]]:
    overrides: dict = {"frontier": {"model": model}}
    if spawn:
        overrides["robot"] = {"spawn": spawn}
    env = frontier_gym.parallel_env("hotel", max_cycles=max(CHECKPOINTS), **overrides)
    env.reset(seed=seed)
    policy = FrontierTeam(env, choice="utility", n=n)
    shares, explored = [], []
    t, ended, info = 0, False, {}
    for c in CHECKPOINTS:
        while t < c and not ended:
            _, _, terms, truncs, infos = env.step(policy.act())
            t, info = t + 1, infos["robot_0"]
            ended = any(terms.values()) or any(truncs.values())
        # An episode that ended early (explored threshold) counts with its final map.
        shares.append(room_share(env.sim))
        explored.append(info["explored_fraction"])
    return {"room_share": shares, "explored": explored}


def mean_se(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error over the first axis (seeds)."""
    se = values.std(axis=0, ddof=1) / np.sqrt(len(values)) if len(values) > 1 else 0 * values[0]
    return values.mean(axis=0), se


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4, 5])
    parser.add_argument("--models", nargs="+", choices=MODELS, default=list(MODELS))
    parser.add_argument("--out", default="runs/room_share")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    results: dict[str, dict[str, dict[str, dict[str, list[list[float]]]]]] = {}
    for model in args.models:
        results[model] = {}
        for start in ("lobby", "north-east"):
            spawns = {s: (north_east_spawn(s) if start == "north-east" else None) for s in args.seeds}
            results[model][start] = {}
            for n in EXPONENTS:
                runs = [run(n, s, spawns[s], model) for s in args.seeds]
                row = {k: [r[k] for r in runs] for k in ("room_share", "explored")}
                results[model][start][str(n)] = row
                shares, se = mean_se(np.array(row["room_share"]))
                explored, explored_se = mean_se(np.array(row["explored"]))
                cells = " | ".join(f"{m:.3f} ± {e:.3f}" for m, e in zip(shares, se))
                print(f"| {model} | {start} | {n:g} | {cells} | {explored[-1]:.3f} ± {explored_se[-1]:.3f} |", flush=True)
    (out / "room_share_vs_n.json").write_text(
        json.dumps({"seeds": args.seeds, "checkpoints": CHECKPOINTS, "results": results}, indent=2)
    )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    panels = [(model, start) for model in results for start in results[model]]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.5 * len(panels), 3.6), sharey=True, squeeze=False)
    for ax, (model, start) in zip(axes[0], panels):
        for i, c in enumerate(CHECKPOINTS):
            stats = [mean_se(np.array(results[model][start][str(n)]["room_share"])[:, i]) for n in EXPONENTS]
            ax.errorbar(EXPONENTS, [m for m, _ in stats], yerr=[e for _, e in stats], marker="o", capsize=3,
                        label=f"step {c}")
        ax.set_title(f"{model}, start: {start}")
        ax.set_xlabel("n in U = A / dⁿ")
    axes[0][0].set_ylabel("room share of explored free area")
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(out / "room_share_vs_n.png", dpi=120)


if __name__ == "__main__":
    main()
