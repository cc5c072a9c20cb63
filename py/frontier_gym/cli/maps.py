"""``frontier-gym maps``: a dataset of generated buildings as ROS maps."""

from __future__ import annotations

import argparse
from typing import Any

from frontier_gym.cli.args import float_in, int_in, out_dir
from frontier_gym.datasets import STYLES


def styles_list(text: str) -> tuple[str, ...]:
    """``--styles``: comma-separated known styles."""
    from frontier_gym.datasets import check_styles

    try:
        return check_styles([s.strip() for s in text.split(",") if s.strip()])
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_parser(sub: Any) -> None:
    """Add the ``maps`` subcommand to ``sub``."""
    mp = sub.add_parser("maps", help="write a dataset of procedural buildings as ROS maps (YAML + PGM) with a manifest",
                        description="A dataset of generated buildings as ROS map_server maps with manifest.json.")
    mp.add_argument("--out", type=out_dir, required=True, metavar="DIR", help="folder to write NNN_<style>.yaml/.pgm and manifest.json into")
    mp.add_argument("--count", type=int_in(1, 100_000), default=50, help="number of maps, in [1, 100000] (default: 50)")
    mp.add_argument("--seed", type=int_in(0, 2**63 - 1), default=0, help="dataset seed, in [0, 2^63) (default: 0)")
    mp.add_argument("--test-fraction", type=float_in(0.0, 1.0), default=0.2, metavar="F",
                    help="the split the manifest records, in [0, 1] (default: 0.2)")
    mp.add_argument("--styles", type=styles_list, default=None, metavar="A,B",
                    help="comma-separated map styles to cycle through, of " + ", ".join(STYLES) + " (default: all)")
    mp.add_argument("--quiet", action="store_true", help="no progress")
    mp.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from frontier_gym.datasets import generate_maps

    manifest = generate_maps(args.out, args.count, args.seed, args.test_fraction, progress=not args.quiet,
                             styles=args.styles or STYLES)
    test = sum(m["split"] == "test" for m in manifest["maps"])
    print(f"wrote {manifest['count']} maps ({test} in the test split) and manifest.json to {args.out}")
    return 0
