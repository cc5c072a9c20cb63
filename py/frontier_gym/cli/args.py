"""What every subcommand shares: exit codes, the parser whose errors are one line, argument
types that reject a bad value with "got X; allowed: Y" (argparse names the option), and the
flags several subcommands take."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

USAGE_ERROR = 2
RUNTIME_ERROR = 1
SEED_MAX = 2**64 - 1
#: Largest step budget (episode.max_steps is a 32-bit count).
STEPS_MAX = 2**32 - 1


#: The longest word an error line shows (as the compiled module's errors): a value typed on the
#: command line is cut there, so that no error echoes megabytes.
MAX_WORD = 120


def one_line(text: str) -> str:
    """``text`` with its line breaks and runs of spaces folded into single spaces, every word
    longer than :data:`MAX_WORD` cut to its start and an ellipsis."""
    return " ".join(w if len(w) <= MAX_WORD else w[: MAX_WORD - 1] + "…" for w in str(text).split())


class Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (no usage block), exit code 2."""

    def error(self, message: str) -> Any:
        self.exit(USAGE_ERROR, f"{self.prog}: error: {one_line(message)} (usage: {self.prog} --help)\n")

    def _get_value(self, action: argparse.Action, arg_string: str) -> Any:
        # argparse reports a type check's ValueError or TypeError as the argument's error; an
        # OSError of a path check (a name too long for the OS, a folder one may not read) too.
        try:
            return super()._get_value(action, arg_string)
        except OSError as e:
            raise argparse.ArgumentError(action, f"{e.strerror or e}: {arg_string!r}") from None


def int_in(lo: int, hi: int | None = None) -> Callable[[str], int]:
    # Bounds one past a power of two read better as 2^k: [0, 2^64) rather than its digits.
    top = f"2^{(hi + 1).bit_length() - 1})" if hi is not None and hi > 10**6 and (hi + 1) & hi == 0 else f"{hi}]"
    allowed = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {top}"

    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}") from None
        if value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}")
        return value

    return parse


def float_in(lo: float, hi: float | None = None, lo_open: bool = False) -> Callable[[str], float]:
    low = f"> {lo:g}" if lo_open else f">= {lo:g}"
    allowed = f"a number {low}" if hi is None else f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}") from None
        if not math.isfinite(value) or value < lo or (lo_open and value == lo) or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}")
        return value

    return parse


def check_writable(path: Path, text: str) -> None:
    """``path`` can be created: its nearest existing ancestor is a writable directory."""
    ancestor = path.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(f"got {text!r}: {ancestor} is a file, not a folder; allowed: a writable path")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"got {text!r}: {ancestor} is not writable; allowed: a writable path")


def out_file(suffix: str) -> Callable[[str], str]:
    """A file to write, named ``*<suffix>`` (the format written is the suffix's)."""

    def parse(text: str) -> str:
        path = Path(text)
        if path.suffix.lower() != suffix:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: a file name ending in {suffix} (that format is written)")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"got {text!r}: a folder; allowed: a {suffix} file")
        if path.exists() and not path.is_file():  # a pipe would block the command after all its work
            raise argparse.ArgumentTypeError(f"got {text!r}: not a regular file (a pipe or a device); allowed: a {suffix} file")
        check_writable(path, text)
        return text

    return parse


def out_dir(text: str) -> str:
    """A folder to write into (created if missing)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"got {text!r}: an existing file; allowed: a folder (created if missing)")
    if not path.exists():
        check_writable(path, text)
    elif not os.access(path, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"got {text!r}: the folder is not writable")
    else:
        # A pipe where a result file goes would block the command after all its work.
        special = next((e.name for e in os.scandir(path) if not (e.is_file() or e.is_dir())), None)
        if special is not None:
            raise argparse.ArgumentTypeError(f"got {text!r}: it holds {special[:60]!r}, not a regular file (a pipe or a device); "
                                             "allowed: a folder of regular files")
    return text


def in_dir(text: str) -> str:
    if not Path(text).is_dir():
        what = "a file" if Path(text).exists() else "no such folder"
        raise argparse.ArgumentTypeError(f"got {text!r}: {what}; allowed: an existing folder")
    return text


def model_file(text: str) -> str:
    """A model file written by ``frontier-gym train`` (or its RLlib checkpoint), or the name of a
    shipped model (:mod:`frontier_gym.models`), which becomes the path of its ``policy.pt``."""
    from frontier_gym import models

    try:
        text = models.resolve(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"got {text!r}: neither a model file nor a shipped model name ({e})") from None
    path = Path(text)
    if path.is_dir() and (path / "rllib_checkpoint.json").is_file():
        return text  # a checkpoint of frontier-gym train --engine rllib
    if path.is_dir():
        raise argparse.ArgumentTypeError(
            f"got {text!r}: a folder; allowed: the model.zip or policy.pt written by frontier-gym train, its RLlib checkpoint (or a "
            "stable-baselines3 .zip with --trust-model)"
        )
    if path.exists() and not path.is_file():
        raise argparse.ArgumentTypeError(f"got {text!r}: not a regular file (a pipe or a device); allowed: a model file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"got {text!r}: no such file; allowed: a model file")
    return text


def model_arg(text: str) -> str:
    """``--model``: checked as :func:`model_file`, kept as given (a shipped name labels tables)."""
    model_file(text)
    return text


def scenario_arg(text: str) -> str:
    """A shipped scenario name or a TOML file (the core names the allowed scenarios)."""
    allowed = "allowed: a shipped scenario name or a .toml file"
    if not text.strip():
        raise argparse.ArgumentTypeError(f"got an empty name; {allowed}")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"got {text!r}: a folder; {allowed}")
    if path.exists() and not path.is_file():
        raise argparse.ArgumentTypeError(f"got {text!r}: not a regular file (a pipe or a device); {allowed}")
    if path.is_file() and path.suffix.lower() != ".toml":
        raise argparse.ArgumentTypeError(f"got {text!r}: a file that is not a .toml scenario; {allowed}")
    if path.suffix.lower() == ".toml" and not path.exists():
        raise argparse.ArgumentTypeError(f"got {text!r}: no such file; {allowed}")
    return text


def agent_arg(text: str) -> str:
    from frontier_gym.evaluation.evaluate import parse_agent

    try:
        name, params = parse_agent(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"got {text!r}: {e}") from None
    if name == "model":
        model_file(str(params["path"]))  # a shipped name stays a name: it labels the tables
    return text


def detector_arg(text: str) -> str:
    from frontier_gym import frontier_detectors

    names = frontier_detectors()
    if text not in names:
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {', '.join(names)}")
    return text


#: ``--split`` not given: ``test`` for a dataset written by ``frontier-gym maps`` (its
#: ``manifest.json`` records the split), ``all`` for a folder of one's own maps.
AUTO_SPLIT = "auto"


def split_of_folder(map_dir: str, default_split: str) -> str:
    """``default_split``, or for :data:`AUTO_SPLIT` the split a folder's maps are played in."""
    if default_split != AUTO_SPLIT:
        return default_split
    return "test" if (Path(map_dir) / "manifest.json").is_file() else "all"


def dataset_overrides(args: argparse.Namespace, default_split: str) -> dict[str, Any]:
    """The ``[world]`` overrides of ``--map-dir`` (absolute), ``--split`` (``default_split``
    when not given, see :func:`split_of_folder`), ``--test-fraction``, ``--map-resolution`` and
    ``--skip-bad-maps``; none without ``--map-dir``."""
    if args.map_dir is None:
        for flag in ("split", "test_fraction", "map_resolution"):
            if getattr(args, flag) is not None:
                raise ValueError(f"--{flag.replace('_', '-')} needs --map-dir")
        if getattr(args, "skip_bad_maps", False):
            raise ValueError("--skip-bad-maps needs --map-dir")
        return {}
    world: dict[str, Any] = {
        "generator": "dataset",
        "map_dir": os.path.abspath(args.map_dir),
        "split": args.split or split_of_folder(args.map_dir, default_split),
    }
    if args.test_fraction is not None:
        world["test_fraction"] = float(args.test_fraction)
    if args.map_resolution is not None:
        world["map_resolution"] = float(args.map_resolution)
    if getattr(args, "skip_bad_maps", False):
        world["skip_bad_maps"] = True
    return {"world": world}


def frontier_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The ``[frontier]`` overrides of ``--frontier-model`` and ``--safe-range``."""
    if args.frontier_model is None:
        if args.safe_range is not None:
            raise ValueError("--safe-range needs --frontier-model safe_region")
        return {}
    frontier: dict[str, Any] = {"model": args.frontier_model}
    if args.safe_range is not None:
        if args.frontier_model != "safe_region":
            raise ValueError("--safe-range needs --frontier-model safe_region")
        frontier["safe_range"] = float(args.safe_range)
    return {"frontier": frontier}


def add_dataset_flags(p: argparse.ArgumentParser, default_split: str) -> None:
    p.add_argument("--map-dir", type=in_dir, default=None, metavar="DIR",
                   help="play on the maps of this folder (world.generator = \"dataset\")")
    default = (
        "the test split for a dataset written by frontier-gym maps (it has a manifest.json), every map of any other folder"
        if default_split == AUTO_SPLIT else default_split
    )
    p.add_argument("--split", choices=["all", "train", "test"], default=None,
                   help=f"with --map-dir: which maps, train/test split by file name (default: {default})")
    p.add_argument("--test-fraction", type=float_in(0.0, 1.0), default=None, metavar="F",
                   help="with --map-dir: share of file names in the test split, in [0, 1] (default: 0.2)")
    p.add_argument("--map-resolution", type=float_in(0.0, lo_open=True), default=None, metavar="M",
                   help="with --map-dir: metres per pixel of bare PGM/PNG maps")
    p.add_argument("--skip-bad-maps", action="store_true",
                   help="with --map-dir: a map that does not load is skipped with a one-line warning (the next map of the "
                        "split plays; the results count the skipped maps) instead of stopping the run")


def add_frontier_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frontier-model", choices=["standard", "safe_region"], default=None,
                   help="frontiers the agents see: standard, or Visser & Slamet's safe regions (default: the scenario's)")
    p.add_argument("--safe-range", type=float_in(0.0, lo_open=True), default=None, metavar="M",
                   help="with --frontier-model safe_region: r_safe in metres, at most the lidar range (default: 3)")


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", type=out_file(".json"), default=None, metavar="FILE.json",
                   help="also write the results to this JSON file")


def robots_of(scenario: str) -> int:
    from frontier_gym._core import scenario_robots

    return int(scenario_robots(scenario))


def scenario_folders(scenarios: list[str]) -> list[str]:
    """One distinct sub-folder name per scenario: its file stem, numbered ``_2``, ``_3``, …
    when stems repeat (``a/office.toml`` and ``b/office.toml`` must not share a folder)."""
    taken: set[str] = set()
    names = []
    for scenario in scenarios:
        stem = Path(scenario).stem or "scenario"
        name, k = stem, 1
        while name in taken:
            k += 1
            name = f"{stem}_{k}"
        taken.add(name)
        names.append(name)
    return names
