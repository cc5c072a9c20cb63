"""Evaluation metrics: overlap between robots, explored area per region, episode GIFs."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import frontier_gym
from frontier_gym.evaluation import evaluate as ev


def test_region_areas_count_explored_cells_per_label() -> None:
    labels = np.array([[0, 1, 1], [2, 3, 3], [3, 3, 4]], dtype=np.uint8)
    states = np.array([[2, 1, 0], [1, 1, 3], [0, 1, 1]], dtype=np.uint8)
    explorable = np.array([[False, True, True], [True, True, True], [True, True, False]])
    areas = ev.region_areas(labels, states, explorable, 0.25)
    # Label 4 sits on a non-explorable cell only: no entry; unknown cells do not count.
    assert areas == {"lobby": 0.25, "corridor": 0.25, "room": 0.75}


def test_region_areas_sum_to_at_most_the_explored_area() -> None:
    rng = np.random.default_rng(0)
    states = rng.integers(0, 4, size=(50, 60)).astype(np.uint8)
    explorable = rng.random((50, 60)) < 0.7
    labels = np.where(explorable, rng.integers(1, 4, size=(50, 60)), 0).astype(np.uint8)
    explored = np.count_nonzero((states != 0) & explorable) * 0.01
    full = ev.region_areas(labels, states, explorable, 0.01)
    assert set(full) == {"lobby", "corridor", "room"}
    assert sum(full.values()) == pytest.approx(explored, rel=1e-12), "every explorable cell is labelled"
    labels[:10] = 0  # some explorable cells without a region
    partial = ev.region_areas(labels, states, explorable, 0.01)
    assert sum(partial.values()) < explored - 0.5


def _explorable_area(scenario: str, robots: int, seed: int) -> tuple[float, np.ndarray, np.ndarray]:
    env = frontier_gym.parallel_env(scenario, robots=robots)
    env.reset(seed=seed)
    return float(env.sim.explorable().sum() * env.sim.resolution**2), env.sim.explorable(), env.sim.region_labels()


def test_eval_reports_overlap_and_region_areas_on_the_hotel(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = ev.evaluate("hotel", ["nearest"], [0], steps=40, robots=2, out=str(tmp_path), progress=False)
    (run,) = json.loads((tmp_path / "runs.json").read_text())
    assert run == json.loads(json.dumps(runs[0])), "the JSON holds the returned runs"
    # The two robots start a metre apart in the lobby: their first scans overlap a lot.
    assert run["overlap_m2"] > 10.0
    assert 0.3 < run["overlap_fraction"] <= 1.0
    regions = {k: v for k, v in run.items() if k.startswith("explored_") and k.endswith("_m2") and k != "explored_m2"}
    assert set(regions) == {"explored_lobby_m2", "explored_corridor_m2", "explored_room_m2"}
    assert all(f"{k}_at_300" in run for k in [*regions, "explored_m2", "room_share"])
    assert run["explored_lobby_m2"] > 0.0
    area, explorable, labels = _explorable_area("hotel", 2, 0)
    assert (labels[explorable] != 0).all(), "the hotel labels every explorable cell"
    assert sum(regions.values()) == pytest.approx(run["explored_m2"], rel=1e-9)
    assert run["explored_m2"] == pytest.approx(run["explored_fraction"] * area, rel=1e-9)
    assert run["explored_m2_at_300"] == run["explored_m2"], "a 40-step episode: step 300 is the end"
    header = (tmp_path / "runs.csv").read_text().splitlines()[0].split(",")
    assert {"overlap_m2", "overlap_fraction", "explored_room_m2", "explored_corridor_m2_at_300"} <= set(header)
    printed = capsys.readouterr().out
    assert "overlap %" in printed and "explored area per region" in printed


def test_eval_overlap_is_zero_for_one_robot() -> None:
    (hotel,) = ev.evaluate("hotel", ["nearest"], [1], steps=25, robots=1, progress=False)
    assert hotel["overlap_m2"] == 0.0 and hotel["overlap_fraction"] == 0.0
    assert hotel["explored_m2"] > 0.0
    assert sum(v for k, v in hotel.items() if k.startswith("explored_") and k.endswith("_m2") and k != "explored_m2") == pytest.approx(hotel["explored_m2"])
    (office,) = ev.evaluate("office", ["nearest"], [1], steps=10, robots=1, progress=False)
    assert office["overlap_m2"] == 0.0
    assert office["room_share"] is None
    assert not any(k.startswith("explored_room") for k in office), "no region labels, no region areas"


def test_default_gif_stride_bounds_the_frame_count(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from PIL import Image

    monkeypatch.setattr(ev, "GIF_FRAMES", 5)
    (run,) = ev.evaluate("hotel", ["random"], [0], steps=21, robots=2, progress=False, gif=str(tmp_path))
    path = Path(run["gif"])
    assert path == tmp_path / "random.gif"
    with Image.open(path) as im:
        # Every ceil(21 / 4) = 6 steps: reset, steps 6, 12, 18 and the last (21).
        assert im.format == "GIF" and im.n_frames == 5


def test_gif_without_pillow_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "PIL", None)
    with pytest.raises(RuntimeError, match="Pillow"):
        ev.evaluate("hotel", ["random"], [0], steps=3, robots=2, progress=False, gif=str(tmp_path / "g"))
    assert not (tmp_path / "g").exists(), "nothing runs before the check"
    with pytest.raises(ValueError, match="gif_every"):
        ev.evaluate("hotel", ["random"], [0], steps=3, robots=2, progress=False, gif_every=-1)


def test_the_console_table_keeps_wide_values_apart(capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: every column was 16 characters wide, so a value such as "1.23e+03 ± 4.6e+02
    (2/2)" ran into its neighbour and the table could not be read back."""
    run = {
        "agent": "utility_team_n1", "explored_fraction": 0.99, "steps_to_90": 1234, "steps_to_95": 1734,
        "path_length_m": 1234.5, "collisions": 987654, "given_up_goals": 12345, "overlap_fraction": 0.5,
        "room_share": 0.25, f"room_share_at_{ev.ROOM_SHARE_STEP}": 0.25, "decision_ms": 0.1, "detector_ms": 0.05,
        "explored_room_m2": 123.4, f"explored_room_m2_at_{ev.ROOM_SHARE_STEP}": 12.3, "end_reason": "budget",
    }
    other = {**run, "steps_to_90": 1690, "collisions": 8, "path_length_m": 9.87, "end_reason": "no_frontier_left"}
    ev._print_table([run, other], "office", 1, 2000)
    lines = capsys.readouterr().out.splitlines()
    header, row = lines[1], lines[2]
    cells = [c for c in row.split("  ") if c.strip()]
    assert len(cells) == 12, f"columns ran together: {row!r}"
    assert cells[2].strip() == "1.46e+03 ± 3.2e+02 (2/2)", cells
    # Episodes that ended with no frontier left / at the explored threshold / at the budget.
    assert header.split()[-1] == "frontier/threshold/budget" and cells[-1].strip() == "1/0/1", (header, cells)
    assert len(header) == len(row), "the header's columns end where the values' do"
    region_header, region_row = lines[4], lines[5]
    assert region_header.split() == ["agent", f"room@{ev.ROOM_SHARE_STEP}", "room"]
    assert len([c for c in region_row.split("  ") if c.strip()]) == 3, region_row
