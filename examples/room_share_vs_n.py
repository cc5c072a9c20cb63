"""Does the exponent n of U = A/dⁿ send robots into rooms? (Visser & Slamet, §1.3)

The seed paper reports that with a small n two robots in the Hotel Arena "have a tendency to
stay in the corridors", and that a larger n "can be used to direct the robots into the rooms".
This experiment repeats that comparison on the `hotel` scenario: two robots, the utility
baseline of Algorithm 1 re-assigned on every step, n in {0.5, 1, 2, 3, 4}, several seeds (each
seed is another hotel: rooms, doors and corridor lengths vary), from the paper's two starts:
the lobby (the scenario's spawn) and the far north-east end of the corridors.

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


def run(n: float, seed: int, spawn: list[list[float]] | None) -> dict[str, list[float]]:
    overrides = {"robot": {"spawn": spawn}} if spawn else {}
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4, 5])
    parser.add_argument("--out", default="runs/room_share")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    results: dict[str, dict[str, dict[str, list[list[float]]]]] = {}
    for start in ("lobby", "north-east"):
        spawns = {s: (north_east_spawn(s) if start == "north-east" else None) for s in args.seeds}
        results[start] = {}
        for n in EXPONENTS:
            runs = [run(n, s, spawns[s]) for s in args.seeds]
            results[start][str(n)] = {k: [r[k] for r in runs] for k in ("room_share", "explored")}
            shares = np.array(results[start][str(n)]["room_share"])
            explored = np.array(results[start][str(n)]["explored"])
            se = shares.std(axis=0, ddof=1) / np.sqrt(len(args.seeds)) if len(args.seeds) > 1 else 0 * shares[0]
            cells = "  ".join(f"{m:.3f} ± {e:.3f}" for m, e in zip(shares.mean(axis=0), se))
            print(f"{start:>10}  n = {n:<4} room share at {CHECKPOINTS}: {cells}   explored at {CHECKPOINTS[-1]}: "
                  f"{explored[:, -1].mean():.3f}", flush=True)
    (out / "room_share_vs_n.json").write_text(
        json.dumps({"seeds": args.seeds, "checkpoints": CHECKPOINTS, "results": results}, indent=2)
    )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, start in zip(axes, results):
        for i, c in enumerate(CHECKPOINTS):
            means = [np.mean(np.array(results[start][str(n)]["room_share"])[:, i]) for n in EXPONENTS]
            errs = [np.std(np.array(results[start][str(n)]["room_share"])[:, i], ddof=1) / np.sqrt(len(args.seeds))
                    if len(args.seeds) > 1 else 0.0 for n in EXPONENTS]
            ax.errorbar(EXPONENTS, means, yerr=errs, marker="o", capsize=3, label=f"step {c}")
        ax.set_title(f"start: {start}")
        ax.set_xlabel("n in U = A / dⁿ")
    axes[0].set_ylabel("room share of explored free area")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out / "room_share_vs_n.png", dpi=120)


if __name__ == "__main__":
    main()
