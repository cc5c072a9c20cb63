"""Behaviour cloning of a baseline, then MaskablePPO, on the office track; every checkpoint and
two baselines scored on the validation episodes.

    pip install 'frontier-gym[sb3]'
    python examples/pretrain_frontier_policy.py --out runs/office-frontier-bc

The views, episodes and PPO batches of the shipped ``office-frontier`` recipe (32-pixel views
of 0.5 m, the track's 2000-step episodes, 8 worlds, ``n_steps`` and batch 256, 4 epochs), with
demonstrations of ``utility:n=2`` (30 episodes, 8 epochs of fitting) and PPO without an
entropy bonus, so that it starts from the cloned policy rather than away from it (by default
at a learning rate of 10⁻⁴). The shipped model itself is

    python examples/pretrain_frontier_policy.py --policy FrontierRowPolicy --previous-goal --learning-rate 3e-5 --clip-range 0.1 --timesteps 300000

(``examples/train_shipped_models.py office-frontier`` trains the same, bit for bit). Checkpoint
0 is the cloned policy before any PPO step. Validation episodes: seeds 10⁶ … 10⁶ + 5 of the
train split (never the protocol's test seeds), deterministic actions, the track's budget.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from frontier_gym.evaluation.benchmark import TRACKS
from frontier_gym.evaluation.evaluate import run_episode
from frontier_gym.models.files import POLICIES, algo_class
from frontier_gym.training.train import train

VALIDATION_SEEDS = [10**6 + k for k in range(6)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="runs/office-frontier-bc")
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--expert", default="utility:n=2")
    parser.add_argument("--episodes", type=int, default=30, help="demonstration episodes")
    parser.add_argument("--epochs", type=int, default=8, help="passes over the demonstrations per fit")
    parser.add_argument("--dagger-rounds", type=int, default=0, help="DAgger rounds after the cloning")
    parser.add_argument("--dagger-episodes", type=int, default=10, help="episodes the policy drives per round")
    parser.add_argument("--learning-rate", type=float, default=1e-4, help="PPO's, after the cloning")
    parser.add_argument("--clip-range", type=float, default=0.2, help="PPO's")
    parser.add_argument("--checkpoint-every", type=int, default=20_000)
    parser.add_argument("--previous-goal", action="store_true",
                        help="observation.previous_goal: the frontier table marks the row chosen last")
    parser.add_argument("--policy", choices=POLICIES, default="MultiInputPolicy",
                        help="FrontierRowPolicy: one score per frontier row as the logits (frontier_gym.training.row_policy)")
    args = parser.parse_args()
    track = TRACKS["office"]
    views = {"crop_size": 32, "global_size": 32, "crop_resolution": 0.5, **({"previous_goal": True} if args.previous_goal else {})}
    overrides = {**track.episode_overrides(track.budget), "observation": views, "action": {"mode": "frontier"}}
    out = Path(args.out)
    start = time.perf_counter()
    train(
        scenario="office", timesteps=args.timesteps, envs=8, out=str(out), seed=0, checkpoint_every=args.checkpoint_every,
        ppo_kwargs={"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": args.learning_rate,
                    "clip_range": args.clip_range, "ent_coef": 0.0, "gamma": 0.99, "gae_lambda": 0.95},
        pretrain={"expert": args.expert, "episodes": args.episodes, "epochs": args.epochs,
                  "dagger_rounds": args.dagger_rounds, "dagger_episodes": args.dagger_episodes},
        policy=args.policy, **overrides,
    )
    print(f"trained in {time.perf_counter() - start:.0f} s")
    record = json.loads((out / "train.json").read_text())["pretrain"]
    print(f"cloning: agreement with {args.expert} {record['fit'][-1]['agreement']:.3f} on its demonstrations")
    for r, done in enumerate(record.get("dagger", []), 1):
        print(f"DAgger round {r}: the policy drove to {np.mean(done['policy_explored']):.4f} explored, "
              f"chose as the expert in {done['agreement_on_policy']:.3f} of its states; "
              f"agreement after the fit {done['fit'][-1]['agreement']:.3f}")

    def score(agent: str, **kw) -> float:
        runs = [run_episode("office", 1, agent, s, track.budget, **kw, **track.episode_overrides(track.budget))
                for s in VALIDATION_SEEDS]
        return float(np.mean([r["explored_fraction"] for r in runs]))

    for path in sorted((out / "checkpoints").glob("*_steps.zip"), key=lambda p: int(p.stem.split("_")[-2])):
        model = algo_class("maskable_ppo").load(str(path), device="cpu")  # this run's own file
        print(f"{path.stem}: validation explored {score(f'model:{path}', loaded_model=(model, overrides)):.4f}")
    for agent in ("nearest", args.expert):
        print(f"{agent}: validation explored {score(agent, observation=views, action={'mode': 'frontier'}):.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
