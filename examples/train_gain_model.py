"""Train the learned gain shipped in ``frontier_gym/models/gains/office-buildings`` (see the docs'
"A learned gain" page).

    pip install 'frontier-gym[sb3]'
    frontier-gym maps --out maps --count 50 --seed 0
    python examples/train_gain_model.py --episodes 150 --validation-episodes 30 --epochs 15 \
        --map-dir maps --map-episodes 150 --map-validation-episodes 30 --out runs/gain-office-buildings

Utility A/dⁿ (n = 2) plays ``--episodes`` office episodes of 1000 steps (seeds from
``TRAIN_SEED_BASE``) and ``--validation-episodes`` more (from ``VALIDATION_SEED_BASE``); every
cluster of every 10th step is labelled with the area a visit to its goal would reveal. A
``GainNet`` is fitted to the training clusters; ``--out`` receives ``gain.pt`` and ``gain.json``
(its errors on the validation clusters next to those of the clusters' own A(f)).
``--install`` copies both into the package's ``models/gains/NAME`` (``--name``, default the
scenario); ``utility_learned`` reads ``office-buildings``.

``--map-dir DIR`` mixes map-dataset episodes in (the train split of the ``frontier-gym maps``
folder ``DIR``, the benchmark's ``buildings`` maps for ``--count 50 --seed 0``): ``--map-episodes``
more training episodes and ``--map-validation-episodes`` more validation ones, drawn by seeds of
the same two bases (the test split's maps are never played). ``--hold-out-style STYLE``
(repeatable) leaves that style's maps out of the training set as well (linked into
``--out``/``train-maps`` without them), so the benchmark's ``generalisation`` track shows maps of
a style the model never met (the track's style is ``cave``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

from frontier_gym.datasets import without_styles
from frontier_gym.training import gain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="office")
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--validation-episodes", type=int, default=30)
    parser.add_argument("--epochs", type=int, default=15)
    parser.add_argument("--out", default="runs/gain-office-buildings")
    parser.add_argument("--map-dir", help="a map dataset folder whose train split is mixed in")
    parser.add_argument("--map-episodes", type=int, default=150)
    parser.add_argument("--map-validation-episodes", type=int, default=30)
    parser.add_argument("--hold-out-style", action="append", default=[], metavar="STYLE",
                        help="a map style never played in training (repeatable; needs --map-dir)")
    parser.add_argument("--install", action="store_true", help="copy the model into frontier_gym/models/gains/NAME")
    parser.add_argument("--name", help="the installed model's folder (default: the scenario)")
    args = parser.parse_args()
    started = time.perf_counter()
    sources = [({}, args.episodes, args.validation_episodes)]
    if args.hold_out_style and not args.map_dir:
        parser.error("--hold-out-style leaves maps of the --map-dir dataset out: give --map-dir")
    if args.map_dir:
        folder = Path(args.map_dir)
        if args.hold_out_style:
            folder = Path(args.out) / "train-maps"
            try:
                without_styles(args.map_dir, args.hold_out_style, folder)
            except ValueError as e:
                parser.error(str(e))
        world = {"generator": "dataset", "map_dir": str(folder.resolve()), "split": "train"}
        sources.append(({"world": world}, args.map_episodes, args.map_validation_episodes))
    train, validation = [], []
    for overrides, episodes, validation_episodes in sources:
        train.append(gain.collect(args.scenario, episodes=episodes, seed_base=gain.TRAIN_SEED_BASE, every=10, **overrides))
        validation.append(gain.collect(args.scenario, episodes=validation_episodes, seed_base=gain.VALIDATION_SEED_BASE,
                                       every=10, **overrides))
    collected = time.perf_counter() - started
    record = gain.fit(gain.GainData.concat(train), gain.GainData.concat(validation), args.out, epochs=args.epochs)
    record = {"scenario": args.scenario, "train_episodes": args.episodes, "validation_episodes": args.validation_episodes,
              **({"map_dir": Path(args.map_dir).name, "map_episodes": args.map_episodes,
                  "map_validation_episodes": args.map_validation_episodes,
                  "held_out_styles": args.hold_out_style} if args.map_dir else {}),
              "collect_seconds": round(collected, 1), **record}
    (Path(args.out) / "gain.json").write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(record, indent=2))
    if args.install:
        target = gain.SHIPPED.parent / (args.name or args.scenario)
        target.mkdir(parents=True, exist_ok=True)
        for name in ("gain.pt", "gain.json"):
            shutil.copy(Path(args.out) / name, target / name)


if __name__ == "__main__":
    main()
