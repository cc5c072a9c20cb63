"""Random spawns on map files land in the largest region a robot can move in. The map is drawn
the way building bitmaps are: white everywhere that is not a wall (no unknown grey), so a
closed room and the outdoors are free space, with printed labels (dark text) in the rooms."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import frontier_gym

RES = 0.05
W, H = 520, 320  # 26 × 16 m


def _building(path: Path) -> Path:
    """A ROS map (YAML + PGM): a building x 0.5–25.5 m, y 2–15.5 m with a corridor wall (two
    doors) and a closed 7 × 7 m room in its north-east corner; a 2 m strip outdoors along the
    south and a 0.5 m margin around; labels printed in the rooms, the closed room and outdoors."""
    from PIL import Image, ImageDraw

    image = Image.new("L", (W, H), 254)
    draw = ImageDraw.Draw(image)

    def rect(x0: float, y0: float, x1: float, y1: float, value: int = 0) -> None:
        # World metres, y up, onto image rows, row 0 at the top.
        draw.rectangle((round(x0 / RES), H - round(y1 / RES), round(x1 / RES) - 1, H - round(y0 / RES) - 1), fill=value)

    rect(0.5, 2.0, 25.5, 2.2)
    rect(0.5, 15.3, 25.5, 15.5)
    rect(0.5, 2.0, 0.7, 15.5)
    rect(25.3, 2.0, 25.5, 15.5)
    rect(0.7, 8.1, 18.3, 8.3)
    rect(3.0, 8.1, 4.0, 8.3, 254)
    rect(12.0, 8.1, 13.0, 8.3, 254)
    rect(18.1, 8.1, 25.3, 8.3)
    rect(18.1, 8.1, 18.3, 15.3)
    for text, (x, y) in {"LAB 101": (2.0, 5.0), "OFFICE 12": (9.0, 12.0), "STORE": (15.0, 4.0),
                         "PLANT ROOM": (20.0, 12.0), "CAR PARK": (6.0, 1.2), "ENTRANCE": (20.0, 1.0)}.items():
        draw.text((round(x / RES), H - round(y / RES)), text, fill=0)
    image.save(path.with_suffix(".pgm"))
    path.write_text(f"image: {path.with_suffix('.pgm').name}\nresolution: {RES}\norigin: [0.0, 0.0, 0.0]\n"
                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return path


def _in_building(p: np.ndarray) -> bool:
    inside = 0.7 <= p[0] < 25.3 and 2.2 <= p[1] < 15.3
    return inside and not (p[0] >= 18.1 and p[1] >= 8.1)


@pytest.fixture(scope="module")
def floor(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _building(tmp_path_factory.mktemp("building") / "floor.yaml")


def test_the_map_has_the_traps(floor: Path) -> None:
    env = frontier_gym.make("office", world={"generator": "file", "map_file": str(floor)})
    env.reset(seed=0)
    truth = env.unwrapped.ground_truth()
    assert truth.shape == (H, W)
    # Axis 0 is iy (south → north).
    assert not truth[10, 300] and not truth[220, 420], "the outdoors and the closed room are free"
    text = truth[int(11.4 / RES):int(12.0 / RES), int(9.0 / RES):int(11.0 / RES)]
    assert 0 < text.sum() < text.size // 2, "a printed label: thin dark strokes"


def test_every_seed_spawns_in_the_building(floor: Path) -> None:
    env = frontier_gym.make("office", world={"generator": "file", "map_file": str(floor)})
    for seed in range(150):
        env.reset(seed=seed)
        pose = env.unwrapped.sim.poses()[0]
        assert _in_building(pose), f"seed {seed}: {pose}"
    # A reset on the map file of a generated scenario draws there too.
    other = frontier_gym.make("office")
    for seed in range(20):
        other.reset(seed=seed, options={"map_file": str(floor)})
        assert _in_building(other.unwrapped.sim.poses()[0]), seed


def test_every_robot_of_a_team_spawns_in_the_building(floor: Path) -> None:
    env = frontier_gym.parallel_env("office", robots=3, world={"generator": "file", "map_file": str(floor)})
    for seed in range(60):
        env.reset(seed=seed)
        poses = env.sim.poses()
        assert all(_in_building(p) for p in poses), f"seed {seed}: {poses}"
        explorable = env.sim.explorable()
        cells = [(int(p[1] / RES), int(p[0] / RES)) for p in poses]
        assert all(explorable[c] for c in cells), "one region: each robot's cell is explorable"


def test_dataset_worlds_spawn_in_the_building(floor: Path, tmp_path: Path) -> None:
    for name in ("a", "b", "c"):
        shutil.copy(floor.with_suffix(".pgm"), tmp_path / f"{name}.pgm")
        (tmp_path / f"{name}.yaml").write_text(floor.read_text().replace("floor.pgm", f"{name}.pgm"))
    env = frontier_gym.make("office", world={"generator": "dataset", "map_dir": str(tmp_path), "test_fraction": 0.0})
    for seed in range(60):
        env.reset(seed=seed)
        assert _in_building(env.unwrapped.sim.poses()[0]), seed


def test_anywhere_spawns_outside_too_and_poses_are_kept(floor: Path) -> None:
    world = {"generator": "file", "map_file": str(floor)}
    env = frontier_gym.make("office", world=world, robot={"spawn_region": "anywhere"})
    outside = 0
    for seed in range(150):
        env.reset(seed=seed)
        outside += not _in_building(env.unwrapped.sim.poses()[0])
    assert outside >= 15, f"{outside} of 150 outside the building's region"
    fixed = frontier_gym.make("office", world=world, robot={"spawn": [[21.0, 11.0, 0.0]]})
    fixed.reset(seed=0)
    np.testing.assert_array_equal(fixed.unwrapped.sim.poses()[0], [21.0, 11.0, 0.0])
    with pytest.raises(frontier_gym.ConfigError, match=r"robot\.spawn_region.*`outdoors`.*`largest` or `anywhere`"):
        frontier_gym.make("office", world=world, robot={"spawn_region": "outdoors"})
