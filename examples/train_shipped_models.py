"""Train the policies shipped in ``frontier_gym.models``, each by its recipe below.

    pip install 'frontier-gym[sb3,plot]'
    python examples/train_shipped_models.py office-frontier --out runs/office-frontier
    python examples/train_shipped_models.py hotel-team-frontier --out runs/hotel-team-frontier
    python examples/train_shipped_models.py office-buildings-frontier --out runs/office-buildings-frontier

The ``office-velocity`` recipe is kept but not shipped: its model explored less than a random
frontier (see the docs' learned policies page).

Each run writes what ``frontier-gym train`` writes (``policy.pt``, ``train.json``,
``model.zip``, ``monitor.monitor.csv``, ``learning_curve.png``) into ``--out``, plus
``card.json``: the model's track of the benchmark protocol, this command, its training wall
time and the machine's core count. Unless its recipe says ``select=False`` (it then ships its
final model), the shipped ``policy.pt`` is the checkpoint (every 40 k steps from half the run
on, and the final model) that explores most on six validation episodes of the train split
(seeds 10⁶ … 10⁶ + 5, the track's budget): PPO's return can collapse late in a run.
``--select-only`` redoes that choice on an existing run. ``--install`` also copies ``policy.pt``, ``train.json``,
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
from typing import Any

import frontier_gym.models
from frontier_gym.datasets import generate_maps, without_styles
from frontier_gym.evaluation.benchmark import (
    DATASET_COUNT,
    DATASET_SEED,
    DATASET_TEST_FRACTION,
    HELD_OUT_STYLE,
    TRACKS,
)
from frontier_gym.training.train import train
from frontier_gym.training.worlds import TrainingWorlds

#: Views of 32 pixels of 0.5 m: the same 16 m window as the default 64 × 0.25 m, at a quarter of
#: the CNN cost.
_VIEWS = {"crop_size": 32, "global_size": 32, "crop_resolution": 0.5}
#: PPO's settings for every recipe (the velocity mode drops the entropy bonus).
_PPO = {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.01,
        "gamma": 0.99, "gae_lambda": 0.95}


def _recipe(track: str, what: str, mode: str, timesteps: int, envs: int, views: dict[str, Any] | None = None,
            **extra: Any) -> dict[str, Any]:
    """A recipe on a benchmark track: its episodes (the track's budget, ended only by it or by no
    frontier left), ``views`` (default: the views above), ``mode`` actions."""
    t = TRACKS[track]
    overrides = {**t.episode_overrides(t.budget), "observation": dict(views or _VIEWS), "action": {"mode": mode}}
    return {"track": track, "what": what, "scenario": t.scenario, "timesteps": timesteps, "envs": envs,
            "overrides": overrides, "ppo_kwargs": dict(_PPO), **extra}


RECIPES = {
    "office-frontier": _recipe(
        "office", "MaskablePPO with per-row frontier scores (FrontierRowPolicy), taught by the lookahead teacher "
        "(behaviour cloning and DAgger on the first 1000 steps of each episode) and fine-tuned, choosing a frontier "
        "row every step (frontier action mode) on the office track",
        "frontier", 300_000, 8,
        # The frontier table also marks the row chosen last.
        views={**_VIEWS, "previous_goal": True},
        policy="FrontierRowPolicy",
        # The privileged teacher (rollouts in the true world) explores more than every
        # heuristic; its episodes are slow, so two processes play them, and only the first
        # 1000 steps (the report the learner is judged at) are recorded.
        pretrain={"expert": "lookahead:n=2", "episodes": 24, "steps": 1000, "jobs": 2, "epochs": 8,
                  "dagger_rounds": 2, "dagger_episodes": 8},
        # Small steps from the clone, without an entropy bonus: PPO refines it, not replaces it.
        ppo_kwargs={**_PPO, "learning_rate": 3e-5, "clip_range": 0.1, "ent_coef": 0.0},
        # Six validation episodes cannot tell these checkpoints apart (their spread is the
        # episodes' noise): the final model is shipped.
        select=False,
    ),
    "office-buildings-frontier": _recipe(
        "office", "MaskablePPO with per-row frontier scores (FrontierRowPolicy) reading the planned route and the "
        "learned gain of each frontier row, trained on the office and on the buildings dataset's train split without its caves, "
        "taught by utility A/d^n with that learned gain (behaviour cloning and DAgger), then fine-tuned, "
        "choosing a frontier row every step (frontier action mode)",
        "frontier", 300_000, 8,
        views={**_VIEWS, "previous_goal": True},
        policy="FrontierRowPolicy",
        # Half the worlds are offices, half the buildings of the dataset's train split; caves are
        # left out, and so is every cave of the gain's training, so that the generalisation
        # track's caves stay unseen.
        maps="no-cave",
        # Each row's planned route (the d of A/d^n) and learned gain (its A): with both, the
        # teacher's choice is a function of the row (0.99 of its decisions take the row of
        # largest learned gain / route², 0.63 by the straight-line distance).
        path_distance=True,
        learned_gain="office-buildings-no-cave",
        # The strongest heuristic that reads only the belief, on both tracks.
        pretrain={"expert": "utility_learned:n=2,gain=office-buildings-no-cave", "episodes": 16, "jobs": 2,
                  "epochs": 8, "dagger_rounds": 2, "dagger_episodes": 6},
        ppo_kwargs={**_PPO, "learning_rate": 3e-5, "clip_range": 0.1, "ent_coef": 0.0},
        select=False,
    ),
    "office-velocity": _recipe(
        "office", "PPO commanding forward speed and turn rate (velocity action mode) on the office track",
        "velocity", 300_000, 8, ppo_kwargs={**_PPO, "ent_coef": 0.0},
    ),
    "hotel-team-frontier": _recipe(
        "hotel", "one MaskablePPO policy with per-row frontier scores (FrontierRowPolicy) shared by the two robots "
        "of the hotel track, each choosing a frontier row of its own observation every step (frontier action mode, "
        "team reward), taught by utility A/d^n (n = 1) assigning the team (behaviour cloning and DAgger), then "
        "fine-tuned",
        "frontier", 300_000, 4, team=True, policy="FrontierRowPolicy",
        # Each row also says how near its goal is to the goal the teammate drove to last: what a
        # policy shared by the team needs to split the frontiers as the assignment does.
        views={**_VIEWS, "previous_goal": True, "teammate_goals": True},
        # Utility n = 1 explores most of the heuristics at 1000 steps on this track; both robots'
        # choices are labels, and two DAgger rounds label the states the team policy reaches.
        pretrain={"expert": "utility:n=1", "episodes": 12, "jobs": 2, "epochs": 8, "dagger_rounds": 2,
                  "dagger_episodes": 4},
        ppo_kwargs={**_PPO, "learning_rate": 3e-5, "clip_range": 0.1, "ent_coef": 0.0},
        # A validation episode of two robots costs six of one: the final model is shipped.
        select=False,
    ),
}


#: Validation episodes for choosing the checkpoint to ship: seeds of the train split (below
#: 2**63), never the protocol's test seeds.
VALIDATION_SEEDS = [10**6 + k for k in range(6)]
#: Checkpoints considered: every this many steps from half the run on, and the final model.
SELECT_EVERY = 40_000


def _steps(path: Path) -> int:
    return int(path.stem.split("_")[-2])


def select_checkpoint(name: str, out: Path) -> dict:
    """PPO's return can collapse late in a run: keep the checkpoint that explores most on the
    validation episodes (deterministic actions, the track's budget), and write it as
    ``policy.pt`` + ``train.json`` (the final model stays in ``model.zip``)."""
    import torch

    from frontier_gym.evaluation.evaluate import run_episode
    from frontier_gym.models.files import algo_class

    recipe = RECIPES[name]
    track = TRACKS[recipe["track"]]
    meta = json.loads((out / "train.json").read_text())
    final_steps = int(meta["timesteps"])
    candidates = [c for c in (out / "checkpoints").glob("*_steps.zip")
                  if final_steps // 2 <= _steps(c) < final_steps and _steps(c) % SELECT_EVERY == 0]
    candidates.append(out / "model.zip")
    scores = {}
    for path in sorted(candidates, key=lambda c: final_steps if c.name == "model.zip" else _steps(c)):
        steps = final_steps if path.name == "model.zip" else _steps(path)
        model = algo_class(meta["algo"]).load(str(path), device="cpu")  # this run's own file
        model.multi_agent = recipe.get("team", False)
        # A policy reading the learned gain reads the copy beside it.
        columns = TrainingWorlds.read_by(meta, out)
        model.observation_wrapper = None if columns.native else columns.wrap
        runs = [run_episode(track.scenario, track.robots, f"model:{path}", seed, track.budget,
                            loaded_model=(model, meta["overrides"]), **track.episode_overrides(track.budget))
                for seed in VALIDATION_SEEDS]
        scores[steps] = (sum(r["explored_fraction"] for r in runs) / len(runs), model)
        print(f"  checkpoint {steps}: validation explored {scores[steps][0]:.3f}")
    best = max(scores, key=lambda k: scores[k][0])
    torch.save(scores[best][1].policy.state_dict(), out / "policy.pt")
    meta["timesteps"] = best
    meta["trained_timesteps"] = final_steps
    (out / "train.json").write_text(json.dumps(meta, indent=2))
    return {"selected_timesteps": best, "validation_seeds": VALIDATION_SEEDS,
            "validation_explored": {str(k): round(v[0], 4) for k, v in scores.items()}}


def _training_maps(args: argparse.Namespace, out: Path) -> Path:
    """The train split the recipe plays: the ``buildings`` track's dataset (``--maps``, else
    generated into ``OUT/maps`` as ``frontier-gym maps --count 50 --seed 0`` writes it) without
    the generalisation track's held-out style, linked into ``OUT/maps-no-cave``."""
    folder = Path(args.maps) if args.maps else out / "maps"
    if not (folder / "manifest.json").is_file():
        generate_maps(folder, count=DATASET_COUNT, seed=DATASET_SEED, test_fraction=DATASET_TEST_FRACTION)
    subset = out / f"maps-no-{HELD_OUT_STYLE}"
    without_styles(folder, [HELD_OUT_STYLE], subset)
    return subset


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=list(RECIPES))
    parser.add_argument("--out", default=None, help="run folder (default: runs/NAME)")
    parser.add_argument("--timesteps", type=int, default=None, help="override the recipe's timesteps (not the shipped model then)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--maps", default=None, metavar="DIR",
                        help="the buildings track's maps (frontier-gym maps --count 50 --seed 0) for a recipe that "
                        "trains on them (default: generated into --out)")
    parser.add_argument("--install", action="store_true", help="copy the result into frontier_gym/models/NAME")
    parser.add_argument("--select-only", action="store_true",
                        help="skip training: choose the checkpoint of an existing run in --out (its card.json is kept)")
    args = parser.parse_args()
    recipe = RECIPES[args.name]
    out = Path(args.out or f"runs/{args.name}")
    timesteps = args.timesteps or recipe["timesteps"]
    if args.select_only:
        card = json.loads((out / "card.json").read_text())
        card.update(select_checkpoint(args.name, out))
        (out / "card.json").write_text(json.dumps(card, indent=2) + "\n")
        print(f"{args.name}: shipped checkpoint {card['selected_timesteps']}")
        return _install(args, out)
    start = time.perf_counter()
    worlds = None
    if recipe.get("maps"):
        worlds = [{}, {"world": {"generator": "dataset", "map_dir": str(_training_maps(args, out).resolve()),
                                 "split": "train", "test_fraction": DATASET_TEST_FRACTION}}]
    learned_gain = frontier_gym.models.gain_folder(recipe["learned_gain"]) if recipe.get("learned_gain") else None
    train(
        recipe["scenario"], timesteps=timesteps, envs=recipe["envs"], out=str(out), seed=args.seed,
        ppo_kwargs=dict(recipe["ppo_kwargs"]), team=recipe.get("team", False),
        policy=recipe.get("policy", "MultiInputPolicy"), pretrain=recipe.get("pretrain"), worlds=worlds,
        learned_gain=learned_gain, path_distance=recipe.get("path_distance", False), **recipe["overrides"],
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
    if recipe.get("select", True):
        card.update(select_checkpoint(args.name, out))
    else:
        card["selected_timesteps"] = timesteps
    (out / "card.json").write_text(json.dumps(card, indent=2) + "\n")
    print(f"{args.name}: {timesteps} steps in {wall / 60:.1f} min, shipped checkpoint {card['selected_timesteps']}; {out}")
    return _install(args, out)


def _install(args: argparse.Namespace, out: Path) -> int:
    if args.install:
        target = Path(frontier_gym.models.__file__).parent / args.name
        target.mkdir(parents=True, exist_ok=True)
        for f in ("policy.pt", "train.json", "card.json", "learning_curve.png", "gain.pt", "gain.json"):
            if (out / f).is_file():
                shutil.copy2(out / f, target / f)
        print(f"installed into {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
