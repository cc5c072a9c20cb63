"""A generated map dataset: procedural buildings of varied style and size written as ROS
``map_server`` maps (YAML + PGM) with a manifest, for ``world.generator = "dataset"``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from frontier_gym._core import ConfigError, Simulator, dataset_maps
from frontier_gym.core.spec import shown

#: The styles, in the order maps cycle through: one shipped scenario each (its generator), and
#: ``floorplan`` (the office scenario with the floor-plan generator: rotated rooms, thick slanted
#: and staircase walls, slits, dead ends).
STYLES = ("office", "hotel", "warehouse", "cave", "open_field", "floorplan")


def _uniform(rng: np.random.Generator, lo: float, hi: float, digits: int = 1) -> float:
    return round(float(rng.uniform(lo, hi)), digits)


def style_world(style: str, rng: np.random.Generator) -> dict[str, Any]:
    """The ``[world]`` overrides of one map of ``style``: its size, cell size and generator
    parameters, drawn from ``rng`` within ranges every generator accepts."""
    if style == "office":
        room_min = _uniform(rng, 2.5, 3.5)
        return {
            "width": _uniform(rng, 14.0, 30.0),
            "height": _uniform(rng, 14.0, 30.0),
            "resolution": float(rng.choice([0.025, 0.05])),
            "rooms": {
                "room_min": room_min,
                "room_max": round(room_min + _uniform(rng, 2.0, 3.5), 1),
                "door_width": _uniform(rng, 0.9, 1.3, 2),
            },
        }
    if style == "hotel":
        return {"width": _uniform(rng, 30.0, 38.0), "height": _uniform(rng, 24.0, 30.0), "resolution": 0.05}
    if style == "warehouse":
        return {"width": _uniform(rng, 60.0, 72.0), "height": _uniform(rng, 40.0, 48.0), "resolution": 0.1}
    if style == "cave":
        side = _uniform(rng, 20.0, 40.0)
        return {
            "width": side,
            "height": _uniform(rng, 0.7 * side, side),
            "resolution": 0.1,
            "cave": {"fill": _uniform(rng, 0.42, 0.48, 2)},
        }
    if style == "open_field":
        return {
            "width": _uniform(rng, 20.0, 40.0),
            "height": _uniform(rng, 20.0, 40.0),
            "resolution": 0.1,
            # Gaps narrower than the robot stay open, as in maps users bring (and the set stays
            # as it was published before the scenario started closing them).
            "open_field": {"obstacles": int(rng.integers(10, 41)), "min_gap": 0.0},
        }
    if style == "floorplan":
        return {
            "generator": "floorplan",
            "width": _uniform(rng, 16.0, 30.0),
            "height": _uniform(rng, 12.0, 24.0),
            "resolution": 0.05,
            "floorplan": {
                "rooms": int(rng.integers(3, 9)),
                "walls": int(rng.integers(2, 7)),
                "staircases": int(rng.integers(1, 4)),
                "dead_ends": int(rng.integers(1, 4)),
            },
        }
    raise ValueError(f"unknown map style {shown(style)}: allowed are {', '.join(STYLES)}")


def check_styles(styles: Any, what: str = "styles") -> tuple[str, ...]:
    """``styles`` as a tuple of known, distinct style names (at least one), or a ``ValueError``
    naming the unknown one and the allowed."""
    if isinstance(styles, str) or not styles:
        raise ValueError(f"{what} must be a non-empty list of map styles ({', '.join(STYLES)}), got {shown(styles)}")
    chosen = tuple(styles)
    for style in chosen:
        if style not in STYLES:
            raise ValueError(f"unknown map style {shown(style)} in {what}: allowed are {', '.join(STYLES)}")
    if len(set(chosen)) != len(chosen):
        raise ValueError(f"{what} names a style twice: {shown(list(chosen))}")
    return chosen


def generate_maps(
    out: str | Path, count: int = 50, seed: int = 0, test_fraction: float = 0.2, progress: bool = False,
    styles: tuple[str, ...] | list[str] = STYLES,
) -> dict[str, Any]:
    """Write ``count`` buildings into the folder ``out`` as ``NNN_<style>.yaml`` + ``.pgm``
    (styles cycle through ``styles``, default every one of :data:`STYLES`; sizes, cell sizes,
    parameters and world seeds come from ``seed``, so the same arguments write the same files)
    and ``manifest.json``: per map its files, style, the ``[world]`` overrides it was generated
    with, its world seed, its grid and its split at ``test_fraction``. Returns the manifest."""
    if not 1 <= int(count) <= 100_000:
        raise ValueError(f"count must be in [1, 100000], got {count}")
    if not 0 <= int(seed) < 2**63:
        raise ValueError(f"seed must be in [0, 2**63), got {seed}")
    styles = check_styles(styles)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(int(seed))
    maps = []
    for i in range(int(count)):
        style = styles[i % len(styles)]
        world = style_world(style, rng)
        world_seed = int(rng.integers(0, 2**32))
        sim = Simulator("office" if style == "floorplan" else style, {"world": {**world, "seed": world_seed}})
        name = f"{i:03d}_{style}.yaml"
        sim.save_world(str(out / name))
        height, width = sim.shape
        maps.append(
            {
                "file": name,
                "image": name.replace(".yaml", ".pgm"),
                "style": style,
                "world": world,
                "world_seed": world_seed,
                "width_cells": width,
                "height_cells": height,
                "resolution": sim.resolution,
            }
        )
        if progress:
            print(f"\r{i + 1}/{count} maps", end="", flush=True)
    if progress:
        print()
    try:
        test = set(dataset_maps(str(out), "test", test_fraction))
    except ConfigError:  # no map in the test split
        test = set()
    for m in maps:
        m["split"] = "test" if m["file"] in test else "train"
    manifest = {"count": int(count), "seed": int(seed), "test_fraction": test_fraction, "styles": list(styles),
                "maps": maps}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def without_styles(folder: str | Path, held_out: tuple[str, ...] | list[str], out: str | Path) -> dict[str, Any]:
    """The maps of the :func:`generate_maps` dataset ``folder`` whose style is not in
    ``held_out``, linked (or copied) into the folder ``out`` under the same file names, so each
    keeps its split, with their ``manifest.json``: a training set that never shows a held-out
    style. Returns that manifest."""
    held_out = check_styles(held_out, "held-out styles")
    folder, out = Path(folder), Path(out)
    manifest_file = folder / "manifest.json"
    if not manifest_file.is_file():
        raise ValueError(f"{folder} has no manifest.json: a folder written by `frontier-gym maps` names each map's style")
    manifest = json.loads(manifest_file.read_text())
    kept = [m for m in manifest["maps"] if m["style"] not in held_out]
    if not kept:
        raise ValueError(f"every map of {folder} is of a held-out style ({', '.join(held_out)})")
    out.mkdir(parents=True, exist_ok=True)
    for m in kept:
        for name in (m["file"], m["image"]):
            target = out / name
            target.unlink(missing_ok=True)
            try:
                target.hardlink_to(folder / name)
            except OSError:  # another file system, or links refused
                target.write_bytes((folder / name).read_bytes())
    subset = {**manifest, "held_out_styles": list(held_out), "maps": kept}
    (out / "manifest.json").write_text(json.dumps(subset, indent=2) + "\n")
    return subset
