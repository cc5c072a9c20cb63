"""Lidar ranges against an independent ray/segment intersection in a hand-built square room."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import frontier_gym
from conftest import square_room, write_pgm, write_ros_yaml, write_scenario

RES = 0.05
SIDE = 6.0  # metres, outer
WALL = 0.2  # metres
LO, HI = WALL, SIDE - WALL  # inner wall faces, both axes (origin at 0, 0)


@pytest.fixture(scope="module")
def room_toml(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("room")
    write_pgm(d / "room.pgm", square_room(int(round(SIDE / RES)), int(round(WALL / RES))))
    write_ros_yaml(d / "room.yaml", "room.pgm", resolution=RES)
    return write_scenario(d / "room.toml", "room.yaml", resolution=RES)


def expected_ranges(x: float, y: float, angles: np.ndarray, max_range: float) -> np.ndarray:
    """Distance from (x, y) along each angle to the first inner wall face (segments of the
    square [LO, HI]²), computed in float64 with numpy."""
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(c > 1e-12, (HI - x) / c, np.where(c < -1e-12, (LO - x) / c, np.inf))
        ty = np.where(s > 1e-12, (HI - y) / s, np.where(s < -1e-12, (LO - y) / s, np.inf))
    return np.minimum(np.minimum(tx, ty), max_range)


def _scan_env(room_toml: Path, pose, beams: int = 360, fov: float = 360.0, max_range: float = 10.0):
    env = frontier_gym.make(
        str(room_toml),
        robot={"spawn": [list(pose)]},
        lidar={"noise_std": 0.0, "beams": beams, "fov_deg": fov, "max_range": max_range},
    )
    env.reset(seed=0)
    return env


POSES = [
    (3.0, 3.0, 0.0),  # centre, on cell corners: 45° beams run exactly through the room corners
    (1.7, 4.2, 0.3),
    (0.6, 0.6, 0.0),  # near a corner
    (4.93, 1.234, -2.0),
    (3.0, 3.0, math.pi / 4),
]


@pytest.mark.parametrize("pose", POSES)
def test_ranges_match_ray_segment_intersection(room_toml: Path, pose) -> None:
    env = _scan_env(room_toml, pose)
    np.testing.assert_allclose(env.robot_pose(), pose, atol=1e-12)
    ranges, offsets, returned = env.sim.scan()
    assert len(ranges) == 360
    angles = pose[2] + offsets
    want = expected_ranges(pose[0], pose[1], angles, 10.0)
    err = np.abs(ranges.astype(np.float64) - want)
    worst = int(err.argmax())
    assert err.max() <= RES, (
        f"beam {worst} at {math.degrees(angles[worst]):.3f}°: measured {ranges[worst]:.4f}, "
        f"expected {want[worst]:.4f}"
    )
    assert returned.all()
    # exact multiples of 45° are among the beams (offsets -π + k·1°) and are checked above
    k45 = [i for i, a in enumerate(offsets) if abs(math.degrees(a) / 45 - round(math.degrees(a) / 45)) < 1e-9]
    assert len(k45) == 8
    assert np.all(err[k45] <= RES)


def test_axis_aligned_beams_are_exact(room_toml: Path) -> None:
    """Beams at 0°, 90°, 180°, 270° from a cell centre stop at the wall face to float precision."""
    x, y = 2.025, 3.525
    env = _scan_env(room_toml, (x, y, 0.0), beams=4)
    ranges, offsets, _ = env.sim.scan()
    np.testing.assert_allclose(offsets, [-math.pi, -math.pi / 2, 0.0, math.pi / 2])
    np.testing.assert_allclose(ranges, [x - LO, y - LO, HI - x, HI - y], atol=1e-5)


def test_max_range_beams_do_not_return(room_toml: Path) -> None:
    env = _scan_env(room_toml, (3.0, 3.0, 0.0), beams=72, max_range=3.5)
    ranges, offsets, returned = env.sim.scan()
    want = expected_ranges(3.0, 3.0, offsets, np.inf)
    far = want > 3.5 + RES
    near = want < 3.5 - RES
    assert far.any() and near.any()
    assert not returned[far].any()
    assert np.all(ranges[far] == np.float32(3.5))
    assert returned[near].all()
    np.testing.assert_allclose(ranges[near], want[near], atol=RES)


def test_partial_field_of_view(room_toml: Path) -> None:
    pose = (2.2, 2.9, 1.0)
    env = _scan_env(room_toml, pose, beams=271, fov=270.0)
    ranges, offsets, returned = env.sim.scan()
    assert offsets[0] == pytest.approx(-math.radians(135)) and offsets[-1] == pytest.approx(math.radians(135))
    np.testing.assert_allclose(np.diff(offsets), math.radians(1.0))
    want = expected_ranges(pose[0], pose[1], pose[2] + offsets, 10.0)
    assert np.abs(ranges - want).max() <= RES


def test_scan_builds_the_belief_along_each_beam(room_toml: Path) -> None:
    """After the first (noise-free) scan: the midpoint of each beam is a free cell and a wall
    cell next to its end-point is occupied."""
    pose = (1.7, 4.2, 0.3)
    env = _scan_env(room_toml, pose, beams=90)
    ranges, offsets, _ = env.sim.scan()
    states = env.cell_states()
    angles = pose[2] + offsets
    for r, a in zip(ranges.astype(float), angles):
        c, s = math.cos(a), math.sin(a)
        mx, my = pose[0] + 0.5 * r * c, pose[1] + 0.5 * r * s
        assert states[int(my // RES), int(mx // RES)] == 1
        ex, ey = pose[0] + (r + RES / 2) * c, pose[1] + (r + RES / 2) * s
        ix, iy = int(ex // RES), int(ey // RES)
        assert (states[iy - 1 : iy + 2, ix - 1 : ix + 2] == 2).any()


def test_spawn_pose_inside_a_wall_is_rejected(room_toml: Path) -> None:
    with pytest.raises(frontier_gym.ConfigError, match=r"robot\.spawn"):
        _scan_env(room_toml, (0.1, 3.0, 0.0))
