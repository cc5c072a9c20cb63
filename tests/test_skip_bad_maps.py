"""A map folder with bad maps in it: by default a bad map stops the run and is named; with
``--skip-bad-maps`` (``world.skip_bad_maps``) each bad map is one warning line, the run goes on
on the good maps, and the results count the skipped maps. The single, vector and parallel
environments all skip the same way."""

from __future__ import annotations

import json
import logging
import subprocess
import sys
from pathlib import Path

import pytest

import frontier_gym
from frontier_gym.vector import ExploreVectorEnv


def _folder(root: Path) -> Path:
    maps = root / "maps"
    maps.mkdir()
    env = frontier_gym.make("office", world={"width": 6.0, "height": 6.0})
    for k in range(2):
        env.reset(seed=k)
        env.unwrapped.sim.save_world(maps / f"good_{k}.yaml")
    (maps / "bad_missing.yaml").write_text("image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
                                           "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    (maps / "bad_damaged.pgm").write_bytes(b"P5 garbage")
    return maps


def _eval(maps: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    seeds = [str(s) for s in range(12)]
    return subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "eval", "--scenario", "office", "--map-dir", str(maps),
         "--agent", "nearest", "--steps", "5", "--seeds", *seeds, "--out", str(out), *extra],
        capture_output=True, text=True, timeout=300,
    )


def test_eval_stops_on_a_bad_map_by_default_and_skips_it_with_the_option(tmp_path: Path) -> None:
    maps = _folder(tmp_path)
    stopped = _eval(maps, tmp_path / "stopped")
    assert stopped.returncode == 2, stopped.stderr  # bad input
    assert "bad_missing.yaml" in stopped.stderr or "bad_damaged.pgm" in stopped.stderr, stopped.stderr

    done = _eval(maps, tmp_path / "skipped", "--skip-bad-maps")
    assert done.returncode == 0, done.stderr
    warnings = [line for line in done.stderr.splitlines() if "skipped" in line]
    assert len(warnings) == 2, f"one warning line per bad map, however many episodes meet it: {warnings}"
    assert "skipped 2 map(s) that did not load: bad_damaged.pgm, bad_missing.yaml" in done.stdout, done.stdout
    runs = json.loads((tmp_path / "skipped" / "runs.json").read_text())
    assert len(runs) == 12 and all(r["map"].startswith("good_") for r in runs), [r["map"] for r in runs]
    assert {name for r in runs for name in r["skipped_maps"]} == {"bad_missing.yaml", "bad_damaged.pgm"}


def test_the_option_needs_a_map_folder() -> None:
    r = subprocess.run([sys.executable, "-m", "frontier_gym.cli", "eval", "--skip-bad-maps", "--steps", "5"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--skip-bad-maps needs --map-dir" in r.stderr, r.stderr


def test_every_environment_skips_and_warns(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    maps = _folder(tmp_path)
    world = {"generator": "dataset", "map_dir": str(maps), "skip_bad_maps": True}
    with caplog.at_level(logging.WARNING, logger="frontier_gym"):
        env = frontier_gym.make("office", world=world)
        for seed in range(12):
            env.reset(seed=seed)
            assert Path(env.unwrapped.sim.map_file).name.startswith("good_"), seed
        skipped = {Path(p).name for p, _ in env.unwrapped.sim.skipped_maps()}
        assert skipped == {"bad_missing.yaml", "bad_damaged.pgm"}

        vec = ExploreVectorEnv(4, "office", world=world)
        vec.reset(seed=0)
        assert {Path(p).name for p, _ in vec._batch.skipped_maps()} <= skipped
        vec.close()

        par = frontier_gym.parallel_env("office", robots=1, world=world)
        for seed in range(12):
            par.reset(seed=seed)
        assert {Path(p).name for p, _ in par.sim.skipped_maps()} == skipped
    told = [r.getMessage() for r in caplog.records if "skipped" in r.getMessage()]
    # Warned once per map in the process, however many environments met it.
    mine = [m for m in told if str(maps) in m]
    assert len(mine) == 2 and all("does not load" in m for m in mine), told
