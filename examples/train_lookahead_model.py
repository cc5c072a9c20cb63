"""Train the learned lookahead shipped in ``frontier_gym/models/lookahead/office-buildings`` (see the
docs' "A learned lookahead" page).

    pip install 'frontier-gym[sb3]'
    frontier-gym maps --out maps --count 50 --seed 0
    python examples/train_lookahead_model.py --episodes 36 --validation-episodes 8 \
        --map-dir maps --map-episodes 36 --map-validation-episodes 8 --jobs 2 --out runs/lookahead-a
    python examples/train_lookahead_model.py --first-episode 36 --episodes 64 --validation-episodes 4 \
        --map-dir maps --map-episodes 64 --map-validation-episodes 4 --jobs 2 --out runs/lookahead-b
    python examples/train_lookahead_model.py --data runs/lookahead-a/decisions.npz \
        --data runs/lookahead-b/decisions.npz --episodes 100 --validation-episodes 12 --map-dir maps \
        --map-episodes 100 --map-validation-episodes 12 --out runs/lookahead --install

The lookahead teacher (4 candidates ranked by utility A/dⁿ, n = 2, with the shipped learned
gain; 200-step rollouts) plays ``--episodes`` office episodes of 1000 steps (seeds from
``lookahead.TRAIN_SEED_BASE``) and ``--validation-episodes`` more (from
``VALIDATION_SEED_BASE``); with ``--map-dir``, ``--map-episodes`` and ``--map-validation-episodes`` more on the train split of that
``frontier-gym maps`` folder (the test split's maps are never played). Every decision's
candidates and rollout scores are kept in ``--out/decisions.npz`` (``--data`` fits from such a
file again without playing); a ``LookaheadNet`` is fitted to them and ``--out`` receives
``lookahead.pt`` and ``lookahead.json``, and a copy of the learned gain its features read
(``gain.pt``, ``gain.json``: the shipped gain when it played, which the student loads back). The shipped model is the three commands above: two
collection runs, the second with ``--first-episode`` past the first's seeds, fitted together
by ``--data A --data B`` (the episode counts given with ``--data`` are recorded in
``lookahead.json``). ``--install`` copies the four into the package's
``models/lookahead/NAME`` (``--name``, default ``office-buildings``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from frontier_gym.training import gain, lookahead

KEYS = ("features", "advantage", "valid")


def _collect(job: tuple[dict[str, Any], int, int]) -> lookahead.DecisionData:
    overrides, seed, horizon = job
    started = time.perf_counter()
    data = lookahead.collect("office", episodes=1, seed_base=seed, horizon=horizon, **overrides)
    where = "maps" if overrides else "office"
    print(f"{where} seed {seed}: {len(data)} decisions in {time.perf_counter() - started:.0f} s", flush=True)
    return data


def _play(sources: list[tuple[dict[str, Any], int, int]], jobs: int, horizon: int) -> lookahead.DecisionData:
    """Every (overrides, episodes, seed base) episode, one process job each, in seed order."""
    work = [(overrides, base + k, horizon) for overrides, episodes, base in sources for k in range(episodes)]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return lookahead.DecisionData.concat(list(pool.map(_collect, work)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--validation-episodes", type=int, default=8)
    parser.add_argument("--map-dir", help="a map dataset folder whose train split is played too")
    parser.add_argument("--map-episodes", type=int, default=40)
    parser.add_argument("--map-validation-episodes", type=int, default=8)
    parser.add_argument("--first-episode", type=int, default=0,
                        help="seeds from the bases + this (to add episodes to an earlier run's)")
    parser.add_argument("--horizon", type=int, default=200)
    parser.add_argument("--epochs", type=int, default=60)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--data", action="append",
                        help="fit from this decisions.npz instead of playing (repeatable: their decisions together)")
    parser.add_argument("--out", default="runs/lookahead")
    parser.add_argument("--install", action="store_true", help="copy the model into frontier_gym/models/lookahead/NAME")
    parser.add_argument("--name", default="office-buildings")
    args = parser.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    if args.data:
        saved = [np.load(path) for path in args.data]
        train, validation = (lookahead.DecisionData.concat([lookahead.DecisionData(*(f[f"{part}_{k}"] for k in KEYS))
                                                            for f in saved]) for part in ("train", "validation"))
        collect_seconds = sum(float(f["collect_seconds"]) for f in saved)
        # The gain the features were computed with: kept beside the data when it was collected.
        gain_source = next((Path(path).parent for path in args.data if (Path(path).parent / "gain.pt").is_file()),
                           gain.SHIPPED)
    else:
        gain_source = gain.SHIPPED
        world: list[dict[str, Any]] = [{}]
        counts = [(args.episodes, args.validation_episodes)]
        if args.map_dir:
            world.append({"world": {"generator": "dataset", "map_dir": str(Path(args.map_dir).resolve()), "split": "train"}})
            counts.append((args.map_episodes, args.map_validation_episodes))
        first = args.first_episode
        train = _play([(w, c[0], lookahead.TRAIN_SEED_BASE + first) for w, c in zip(world, counts)], args.jobs,
                      args.horizon)
        validation = _play([(w, c[1], lookahead.VALIDATION_SEED_BASE + first) for w, c in zip(world, counts)],
                           args.jobs, args.horizon)
        collect_seconds = time.perf_counter() - started
        np.savez_compressed(out / "decisions.npz", collect_seconds=collect_seconds,
                            **{f"train_{k}": getattr(train, k) for k in KEYS},
                            **{f"validation_{k}": getattr(validation, k) for k in KEYS})
    record = lookahead.fit(train, validation, out, epochs=args.epochs)
    record = {"train_episodes": args.episodes, "validation_episodes": args.validation_episodes,
              **({"map_dir": Path(args.map_dir).name, "map_episodes": args.map_episodes,
                  "map_validation_episodes": args.map_validation_episodes} if args.map_dir else {}),
              "horizon": args.horizon, "collect_seconds": round(collect_seconds, 1), **record}
    (out / "lookahead.json").write_text(json.dumps(record, indent=2) + "\n")
    # The learned gain of the features goes with the student, which reads it back.
    for name in ("gain.pt", "gain.json"):
        if gain_source.resolve() != out.resolve():
            shutil.copy(gain_source / name, out / name)
    print(json.dumps(record, indent=2))
    if args.install:
        target = lookahead.SHIPPED.parent / args.name
        target.mkdir(parents=True, exist_ok=True)
        for name in ("lookahead.pt", "lookahead.json", "gain.pt", "gain.json"):
            shutil.copy(out / name, target / name)


if __name__ == "__main__":
    main()
