"""Worlds from map files (ROS YAML + PGM, bare PGM, PNG) and clear errors for bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import frontier_gym
from conftest import effective_config, write_pgm, write_ros_yaml, write_scenario
from frontier_gym import MapFileError
from frontier_gym._core import save_png


def _office_like_image() -> np.ndarray:
    """120 × 80 px (6 × 4 m at 0.05 m): border walls, a wall hanging from the north edge and a
    block in the south-west, so that a y flip would be visible."""
    img = np.full((80, 120), 254, np.uint8)
    img[:4] = 0
    img[-4:] = 0
    img[:, :4] = 0
    img[:, -4:] = 0
    img[4:30, 60:62] = 0  # from the top (north) edge
    img[66:72, 10:20] = 0  # near the bottom (south), west
    return img


def test_ros_yaml_pgm_ground_truth_matches_the_image(tmp_path: Path) -> None:
    img = _office_like_image()
    write_pgm(tmp_path / "office.pgm", img)
    write_ros_yaml(tmp_path / "office.yaml", "office.pgm", resolution=0.05, origin=(-1.0, 2.0, 0.0))
    toml = write_scenario(tmp_path / "office.toml", "office.yaml", resolution=0.05)
    env = frontier_gym.make(str(toml))
    env.reset(seed=0)
    truth = env.ground_truth()
    assert truth.dtype == np.bool_ and truth.shape == img.shape
    # image row 0 is the north edge; ground_truth()[0] is the south row
    np.testing.assert_array_equal(truth, (img < 128)[::-1])
    assert truth[-10, 60] and not truth[10, 60]  # the hanging wall is in the north rows
    assert truth[10, 15] and not truth[-10, 15]  # the block is in the south rows
    assert env.sim.resolution == pytest.approx(0.05)
    assert env.sim.origin == pytest.approx((-1.0, 2.0))
    assert env.sim.shape == (80, 120)
    assert env.sim.name == "office"  # the file stem
    # the robot spawned in the map's free space, inside the walls
    x, y, _ = env.robot_pose()
    assert -1.0 + 0.2 < x < -1.0 + 5.8 and 2.0 + 0.2 < y < 2.0 + 3.8
    # the same world at every reset
    env.reset(seed=1)
    np.testing.assert_array_equal(env.ground_truth(), truth)
    env.step(env.action_space.sample())


def test_bare_pgm_uses_world_resolution(tmp_path: Path) -> None:
    img = _office_like_image()
    write_pgm(tmp_path / "m.pgm", img)
    toml = write_scenario(tmp_path / "m.toml", "m.pgm", resolution=0.1, extra="[observation]\ncrop_resolution = 0.2\n")
    env = frontier_gym.make(str(toml))
    env.reset(seed=0)
    np.testing.assert_array_equal(env.ground_truth(), (img < 128)[::-1])
    assert env.sim.resolution == pytest.approx(0.1)
    assert env.sim.origin == (0.0, 0.0)


def test_png_map_dark_pixels_are_walls(tmp_path: Path) -> None:
    rgb = np.full((80, 120, 3), 255, np.uint8)
    rgb[:4] = 0
    rgb[-4:] = 0
    rgb[:, :4] = 0
    rgb[:, -4:] = 0
    rgb[4:30, 20:22] = (10, 20, 30)  # dark colour: wall
    rgb[40:50, 80:90] = (200, 180, 160)  # light colour: free
    rgb[60:70, 30:40] = (255, 0, 0)  # mean 85 < 128: wall
    save_png(tmp_path / "m.png", rgb)
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    toml = write_scenario(tmp_path / "m.toml", "m.png", resolution=0.05)
    env = frontier_gym.make(str(toml))
    env.reset(seed=0)
    expected = (rgb.astype(np.uint16).sum(axis=2) // 3 < 128)[::-1]
    np.testing.assert_array_equal(env.ground_truth(), expected)


def test_map_path_is_relative_to_the_scenario_file(tmp_path: Path, monkeypatch) -> None:
    sub = tmp_path / "maps"
    sub.mkdir()
    write_pgm(sub / "m.pgm", _office_like_image())
    write_ros_yaml(sub / "m.yaml", "m.pgm")
    toml = write_scenario(sub / "s.toml", "m.yaml")
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    env = frontier_gym.make("maps/s.toml")
    env.reset(seed=0)
    np.testing.assert_array_equal(env.ground_truth(), (_office_like_image() < 128)[::-1])
    assert toml.parent != tmp_path, "the scenario is not in the working directory"


def test_yaml_cells_a_whole_multiple_of_world_resolution_are_upsampled(tmp_path: Path) -> None:
    img = _office_like_image()
    write_pgm(tmp_path / "m.pgm", img)
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=0.1)
    toml = write_scenario(tmp_path / "m.toml", "m.yaml", resolution=0.05)
    env = frontier_gym.make(str(toml))
    env.reset(seed=0)
    # Each 0.1 m pixel becomes 2 × 2 cells of 0.05 m: the same metres, finer cells.
    assert env.sim.resolution == pytest.approx(0.05)
    assert effective_config(env)["world"]["resolution"] == pytest.approx(0.05)
    np.testing.assert_array_equal(env.ground_truth(), np.kron((img < 128)[::-1], np.ones((2, 2), bool)))


def _walls_cover_source(truth: np.ndarray, wall_px: np.ndarray, src: float, dst: float) -> None:
    """Every source wall pixel (``wall_px`` in grid order, row 0 = south) lies within wall
    cells of ``truth`` (cells of ``dst`` metres, same origin): each cell it overlaps by more
    than a sliver is a wall."""
    eps = 1e-4
    h, w = truth.shape
    for iy, ix in zip(*np.nonzero(wall_px)):
        x0, x1 = int(np.floor(ix * src / dst + eps)), int(np.ceil((ix + 1) * src / dst - eps))
        y0, y1 = int(np.floor(iy * src / dst + eps)), int(np.ceil((iy + 1) * src / dst - eps))
        assert x1 <= w and y1 <= h, "the resampled grid covers the map"
        assert truth[y0:y1, x0:x1].all(), f"source wall pixel ({ix}, {iy}) thinned away"


@pytest.mark.parametrize("res", [0.037, 0.04, 0.032, 0.0368, 0.0247, 0.1, 0.13])
def test_a_ros_map_at_any_resolution_loads_with_the_default_scenario(tmp_path: Path, res: float) -> None:
    # 251 × 181 px (prime sides) with one-pixel walls: the thinnest walls a map can have.
    img = np.full((181, 251), 254, np.uint8)
    img[0] = img[-1] = 0
    img[:, 0] = img[:, -1] = 0
    img[10:60, 50] = 0
    img[70, 3:90] = 0
    img[30:33, 100:103] = 205  # unknown: not explorable
    write_pgm(tmp_path / "m.pgm", img)
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=res, origin=(-1.0, 2.0, 0.0))
    env = frontier_gym.make("office", world={"generator": "file", "map_file": str(tmp_path / "m.yaml")})
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs), "the observation geometry is the scenario's"
    assert env.sim.resolution == pytest.approx(0.05), "the world keeps the scenario's cells"
    assert env.sim.origin == pytest.approx((-1.0, 2.0))
    truth = env.ground_truth()
    assert truth.shape == (int(np.ceil(181 * res / 0.05 - 1e-6)), int(np.ceil(251 * res / 0.05 - 1e-6)))
    wall_px = (img != 254)[::-1]
    _walls_cover_source(truth, wall_px, res, 0.05)
    # Free space survives: the resampled free area is at most the source's and not much less.
    free_src = (~wall_px).sum() * res * res
    free_dst = (~truth).sum() * 0.05 * 0.05
    assert free_dst <= free_src + 1e-9
    assert free_dst > 0.5 * free_src, (free_dst, free_src)
    assert not env.sim.explorable()[truth].any(), "walls and unknown pixels are not explorable"
    for _ in range(5):
        # A map this small can be known to the explored threshold from a few scans.
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break


def test_a_one_bit_png_loads_with_the_default_scenario(tmp_path: Path) -> None:
    from PIL import Image

    img = np.ones((53, 131), bool)  # True = white = free
    img[0] = img[-1] = False
    img[:, 0] = img[:, -1] = False
    img[5:40, 60] = False
    Image.fromarray(img).convert("1").save(tmp_path / "plan.png")
    assert Image.open(tmp_path / "plan.png").mode == "1"
    env = frontier_gym.make(
        "office", world={"generator": "file", "map_file": str(tmp_path / "plan.png"), "map_resolution": 0.032}
    )
    env.reset(seed=1)
    truth = env.ground_truth()
    assert truth.shape == (int(np.ceil(53 * 0.032 / 0.05)), int(np.ceil(131 * 0.032 / 0.05)))
    _walls_cover_source(truth, ~img[::-1], 0.032, 0.05)
    # Without map_resolution a bare image has one pixel per cell.
    env = frontier_gym.make("office", world={"generator": "file", "map_file": str(tmp_path / "plan.png")})
    np.testing.assert_array_equal(env.ground_truth(), ~img[::-1])


def test_map_resolution_is_for_bare_images_only(tmp_path: Path) -> None:
    write_pgm(tmp_path / "m.pgm", _office_like_image())
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=0.1)
    world = {"generator": "file", "map_file": str(tmp_path / "m.yaml"), "map_resolution": 0.1}
    with pytest.raises(frontier_gym.ConfigError, match=r"world\.map_resolution.*own `resolution`"):
        frontier_gym.make("office", world=world)
    with pytest.raises(frontier_gym.ConfigError, match=r"world\.map_resolution.*read only when"):
        frontier_gym.make("office", world={"map_resolution": 0.1})


def test_reset_can_choose_a_map_file(tmp_path: Path) -> None:
    write_pgm(tmp_path / "m.pgm", _office_like_image())
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=0.1)
    env = frontier_gym.make("office")
    env.reset(seed=3)
    assert env.map_file is None
    generated = env.ground_truth().copy()
    env.reset(seed=3, options={"map_file": str(tmp_path / "m.yaml")})
    assert env.map_file == str(tmp_path / "m.yaml")
    np.testing.assert_array_equal(env.ground_truth(), np.kron((_office_like_image() < 128)[::-1], np.ones((2, 2), bool)))
    env.reset(seed=3)
    np.testing.assert_array_equal(env.ground_truth(), generated)
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) 'map'.*allowed are 'map_file'"):
        env.reset(seed=3, options={"map": "x"})
    with pytest.raises(FileNotFoundError, match="absent.yaml"):
        env.reset(seed=3, options={"map_file": str(tmp_path / "absent.yaml")})


# --- malformed files -----------------------------------------------------------------------


def _load(tmp_path: Path, name: str, content: bytes | None):
    if content is not None:
        (tmp_path / name).write_bytes(content)
    toml = write_scenario(tmp_path / "bad.toml", name)
    return frontier_gym.make(str(toml))


@pytest.mark.parametrize(
    ("name", "content", "words"),
    [
        ("empty.pgm", b"", "empty"),
        ("trunc.pgm", b"P5\n10 10\n255\n" + b"\xff" * 50, "truncated"),
        ("magic.pgm", b"XX\n10 10\n255\n" + b"\xff" * 100, "magic"),
        ("p6.pgm", b"P6\n10 10\n255\n" + b"\xff" * 300, "P6"),
        ("header.pgm", b"P5\n", "header"),
        ("zero.pgm", b"P5\n0 10\n255\n", "zero"),
        ("maxval.pgm", b"P5\n2 2\n0\n" + b"\x00" * 4, "maxval"),
        ("allwall.pgm", b"P5\n10 10\n255\n" + b"\x00" * 100, "no free"),
        ("ascii_trunc.pgm", b"P2\n3 3\n255\n255 255 255\n", "truncated"),
        ("empty.yaml", b"", "empty"),
    ],
)
def test_malformed_map_files(tmp_path: Path, name: str, content: bytes, words: str) -> None:
    with pytest.raises(MapFileError, match=words) as e:
        _load(tmp_path, name, content)
    assert isinstance(e.value, ValueError)
    assert name in str(e.value)  # the message names the file


def test_truncated_png(tmp_path: Path) -> None:
    save_png(tmp_path / "full.png", np.full((40, 40, 3), 255, np.uint8))
    data = (tmp_path / "full.png").read_bytes()
    with pytest.raises(MapFileError, match="PNG"):
        _load(tmp_path, "cut.png", data[: len(data) // 2])


def test_all_wall_png(tmp_path: Path) -> None:
    save_png(tmp_path / "black.png", np.zeros((20, 20, 3), np.uint8))
    with pytest.raises(MapFileError, match="no free"):
        _load(tmp_path, "black.png", None)


@pytest.mark.parametrize(
    ("yaml", "words"),
    [
        ("image: m.pgm\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", "resolution"),
        ("resolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", "image"),
        ("image: m.pgm\nresolution: fine\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", "resolution"),
        ("image: m.pgm\nresolution: -0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", "resolution"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.5]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", "yaw"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.1\nfree_thresh: 0.5\n", "thresh"),
        ("image: m.pgm\nresolution: 0.05\norigin:\n  x: 0\n", "origin"),
    ],
)
def test_bad_ros_yaml(tmp_path: Path, yaml: str, words: str) -> None:
    write_pgm(tmp_path / "m.pgm", _office_like_image())
    with pytest.raises(MapFileError, match=words):
        _load(tmp_path, "m.yaml", yaml.encode())


def test_huge_declared_size_fails_without_allocating(tmp_path: Path) -> None:
    resource = pytest.importorskip("resource")
    (tmp_path / "huge.pgm").write_bytes(b"P5\n100000 100000\n255\n" + b"\xff" * 100)
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(MapFileError, match="100000") as e:
        _load(tmp_path, "huge.pgm", None)
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert "limit" in str(e.value)
    # The peak resident size barely moves: the header is checked before anything is allocated.
    assert rss_after - rss_before < 100_000  # KiB; 10^10 cells would be 10 GB
    # also a PNG header claiming a huge size (IHDR 60000 × 60000, no data)
    import struct
    import zlib

    ihdr = struct.pack(">IIBBBBB", 60000, 60000, 8, 0, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    png = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", len(ihdr)) + chunk + struct.pack(">I", zlib.crc32(chunk))
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(MapFileError, match="limit"):
        _load(tmp_path, "huge.png", png)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss_before < 100_000  # KiB


@pytest.mark.parametrize("name", ["missing.pgm", "missing.png", "missing.yaml"])
def test_missing_map_file(tmp_path: Path, name: str) -> None:
    with pytest.raises(FileNotFoundError, match=name):
        _load(tmp_path, name, None)


def test_directory_as_map_file(tmp_path: Path) -> None:
    (tmp_path / "dir.pgm").mkdir()
    with pytest.raises(MapFileError, match="regular file"):
        _load(tmp_path, "dir.pgm", None)


def test_yaml_pointing_at_a_missing_image(tmp_path: Path) -> None:
    write_ros_yaml(tmp_path / "m.yaml", "nothere.pgm")
    with pytest.raises(FileNotFoundError, match="nothere.pgm"):
        _load(tmp_path, "m.yaml", None)


def test_map_file_required_for_file_generator(tmp_path: Path) -> None:
    toml = tmp_path / "s.toml"
    toml.write_text('[world]\ngenerator = "file"\n')
    with pytest.raises(frontier_gym.ConfigError, match=r"world\.map_file"):
        frontier_gym.make(str(toml))


# --- property: any small image round-trips ------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402


@settings(max_examples=20, deadline=None)
@given(
    img=hnp.arrays(np.uint8, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=40)),
    fmt=st.sampled_from(["p5", "p2", "png", "yaml"]),
)
def test_any_image_loads_as_its_thresholded_flip(img: np.ndarray, fmt: str) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        h, w = img.shape
        if fmt == "p5":
            name = write_pgm(d / "m.pgm", img).name
        elif fmt == "p2":
            body = "\n".join(" ".join(str(v) for v in row) for row in img)
            (d / "m.pgm").write_text(f"P2\n# comment\n{w} {h}\n255\n{body}\n")
            name = "m.pgm"
        elif fmt == "png":
            save_png(d / "m.png", np.repeat(img[:, :, None], 3, axis=2))
            name = "m.png"
        else:
            write_pgm(d / "m.pgm", img)
            write_ros_yaml(d / "m.yaml", "m.pgm")
            name = "m.yaml"
        # bare images: darker than 128 is a wall; ROS trinary: p = (255 - v) / 255 >= free_thresh
        wall = (img < 128) if fmt != "yaml" else ((255.0 - img) / 255.0 >= 0.196)
        toml = write_scenario(d / "s.toml", name, extra="[robot]\nradius = 0.05\nspawn_clearance = 0.0\n")
        if wall.all():
            with pytest.raises(MapFileError, match="no free"):
                frontier_gym.Simulator(str(toml))
            return
        sim = frontier_gym.Simulator(str(toml))
        assert sim.shape == (h, w)
        np.testing.assert_array_equal(sim.ground_truth(), wall[::-1])
