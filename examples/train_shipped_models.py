"""Train the policies shipped in ``frontier_gym.models``, each by its recipe below.

    pip install 'frontier-gym[sb3,plot]'
    python examples/train_shipped_models.py office-frontier --out runs/office-frontier
    python examples/train_shipped_models.py office-velocity --out runs/office-velocity
    python examples/train_shipped_models.py hotel-team-frontier --out runs/hotel-team-frontier

Each run writes what ``frontier-gym train`` writes (``policy.pt``, ``train.json``,
``model.zip``, ``monitor.monitor.csv``, ``learning_curve.png``) into ``--out``, plus
``card.json``: the model's track of the benchmark protocol, this command, its training wall
time and the machine's core count. ``--install`` also copies ``policy.pt``, ``train.json``,
``card.json`` and the learning curve into the package's ``models/NAME`` folder, where
``frontier-gym eval --model NAME`` and ``frontier-gym benchmark --model NAME`` find them. Then

    frontier-gym benchmark --track office --model office-frontier --out benchmark/office-frontier

evaluates it on the office track's test split with every baseline.

Training worlds are seeded from ``--seed`` and, at every later reset, from ``[0, 2**63)``: never
a test seed of the protocol (``2**63`` and up).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import time
from pathlib import Path

from frontier_gym.train import train

#: The benchmark track's episodes (2000-step budget, ended only by the budget or by no frontier
#: left) with views of 32 pixels of 0.5 m: the same 16 m window as the default 64 × 0.25 m, at a
#: quarter of the CNN cost.
_OFFICE = {
    "episode": {"max_steps": 2000, "explored_threshold": 1.0},
    "observation": {"crop_size": 32, "global_size": 32, "crop_resolution": 0.5},
}

RECIPES = {
    "office-frontier": {
        "track": "office",
        "what": "MaskablePPO choosing a frontier row every step (frontier action mode) on the office track",
        "scenario": "office",
        "timesteps": 400_000,
        "envs": 8,
        "overrides": {**_OFFICE, "action": {"mode": "frontier"}},
        "ppo_kwargs": {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.01,
                       "gamma": 0.99, "gae_lambda": 0.95},
    },
    "office-velocity": {
        "track": "office",
        "what": "PPO commanding forward speed and turn rate (velocity action mode) on the office track",
        "scenario": "office",
        "timesteps": 300_000,
        "envs": 8,
        "overrides": {**_OFFICE, "action": {"mode": "velocity"}},
        "ppo_kwargs": {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.0,
                       "gamma": 0.99, "gae_lambda": 0.95},
    },
    "hotel-team-frontier": {
        "track": "hotel",
        "what": "one MaskablePPO policy shared by the two robots of the hotel track, each choosing a frontier row "
        "of its own observation every step (frontier action mode, team reward)",
        "scenario": "hotel",
        "team": True,
        "timesteps": 300_000,
        "envs": 4,
        "overrides": {
            "episode": {"max_steps": 3000, "explored_threshold": 1.0},
            "observation": {"crop_size": 32, "global_size": 32, "crop_resolution": 0.5},
            "action": {"mode": "frontier"},
        },
        "ppo_kwargs": {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.01,
                       "gamma": 0.99, "gae_lambda": 0.95},
    },
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=list(RECIPES))
    parser.add_argument("--out", default=None, help="run folder (default: runs/NAME)")
    parser.add_argument("--timesteps", type=int, default=None, help="override the recipe's timesteps (not the shipped model then)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--install", action="store_true", help="copy the result into frontier_gym/models/NAME")
    args = parser.parse_args()
    recipe = RECIPES[args.name]
    out = Path(args.out or f"runs/{args.name}")
    timesteps = args.timesteps or recipe["timesteps"]
    start = time.perf_counter()
    train(
        recipe["scenario"], timesteps=timesteps, envs=recipe["envs"], out=str(out), seed=args.seed,
        ppo_kwargs=dict(recipe["ppo_kwargs"]), team=recipe.get("team", False), **recipe["overrides"],
    )
    wall = time.perf_counter() - start
    card = {
        "name": args.name,
        "track": recipe["track"],
        "what": recipe["what"],
        # The command without the run folder: what reproduces the model anywhere.
        "command": "python examples/train_shipped_models.py " + shlex.join(
            [args.name] + (["--timesteps", str(timesteps)] if args.timesteps else []) + (["--seed", str(args.seed)] if args.seed else [])
        ),
        "timesteps": timesteps,
        "seed": args.seed,
        "training_wall_time_s": round(wall, 1),
        "cpu_cores": os.cpu_count(),
    }
    (out / "card.json").write_text(json.dumps(card, indent=2) + "\n")
    print(f"{args.name}: {timesteps} steps in {wall / 60:.1f} min; {out}")
    if args.install:
        import frontier_gym.models

        target = Path(frontier_gym.models.__file__).parent / args.name
        target.mkdir(parents=True, exist_ok=True)
        for f in ("policy.pt", "train.json", "card.json", "learning_curve.png"):
            if (out / f).is_file():
                shutil.copy2(out / f, target / f)
        print(f"installed into {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
