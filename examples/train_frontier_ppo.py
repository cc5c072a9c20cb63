"""Train an exploration policy in a few CPU minutes and plot its learning curve.

The policy picks, every step, one of the K frontier clusters of its observation (the
``frontier`` action mode); the built-in navigator drives towards it. sb3-contrib's MaskablePPO
never picks an empty row. After training, the policy is compared on fixed seeds with two
baselines acting through the same actions: a random cluster, and always the nearest one.

    pip install 'frontier-gym[sb3,plot]'
    python examples/train_frontier_ppo.py --timesteps 20000 --out runs/frontier_ppo

Writes ``policy.pt``, ``train.json``, ``model.zip``, ``monitor.monitor.csv`` and
``learning_curve.png`` into ``--out`` and prints a table of explored fractions.
"""

from __future__ import annotations

import argparse

import numpy as np

import frontier_gym
from frontier_gym.training.train import load_model, model_policy, train

# A 10 m office, small views: big enough to need decisions, small enough to learn quickly.
SCENARIO = "office"
OVERRIDES = {
    "world": {"width": 10.0, "height": 10.0},
    "episode": {"max_steps": 200},
    "action": {"mode": "frontier"},
    "observation": {"crop_size": 36, "global_size": 36, "crop_resolution": 0.3, "max_frontiers": 8},
}


def explored(policy_for, seeds: list[int], steps: int) -> list[float]:
    """Explored fraction after ``steps`` on each seed; ``policy_for(env)`` returns obs → action."""
    out = []
    for seed in seeds:
        env = frontier_gym.make(SCENARIO, **{**OVERRIDES, "episode": {"max_steps": steps}})
        obs, _ = env.reset(seed=seed)
        act = policy_for(env)
        done, info = False, {}
        while not done:
            obs, _, terminated, truncated, info = env.step(act(obs))
            done = terminated or truncated
        out.append(info["explored_fraction"])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timesteps", type=int, default=20_000)
    parser.add_argument("--envs", type=int, default=4)
    parser.add_argument("--out", default="runs/frontier_ppo")
    parser.add_argument("--eval-steps", type=int, default=120)
    args = parser.parse_args()

    path = train(SCENARIO, timesteps=args.timesteps, envs=args.envs, out=args.out, seed=0, **OVERRIDES)
    model, _ = load_model(path)
    seeds = list(range(2000, 2010))

    def random_row(env):
        rng = np.random.default_rng(0)
        return lambda obs: int(rng.choice(np.flatnonzero(env.action_masks())))

    results = {
        "MaskablePPO": explored(lambda env: model_policy(model, env), seeds, args.eval_steps),
        "random cluster": explored(random_row, seeds, args.eval_steps),
        "nearest cluster": explored(lambda env: (lambda obs: 0), seeds, args.eval_steps),
    }
    print(f"explored fraction after {args.eval_steps} steps, seeds {seeds[0]}–{seeds[-1]}:")
    for name, values in results.items():
        print(f"  {name:<16} {np.mean(values):.3f} ± {np.std(values):.3f}")
    print(f"learning curve: {args.out}/learning_curve.png")


if __name__ == "__main__":
    main()
