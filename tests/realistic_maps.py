"""Map files drawn the way real maps are, for the tests of how exploration ends on them.

Each drawing is a function of the cell size that paints a ``(rows, cols)`` array of map_saver
greys (0 wall, 254 free, 205 unknown) in metres, so one plan renders at every resolution:

- ``wedges``: a room with a thick wall slanted at 30°, and boxes turned against a wall, leaving
  wedges narrower than the robot between them;
- ``slits``: two rooms joined by a door, and a pocket behind a slit one or two cells wide
  (after resampling) that no robot passes but a beam can;
- ``aisles``: shelf rows with aisles a little wider than the robot (0.65 m for a 0.2 m robot);
- ``slam``: a building as SLAM renders it: ragged wall edges, small unknown specks inside the
  free space, unknown space outside the walls.

``write(folder, name, resolution)`` writes ``name.pgm`` and ``name.yaml`` (ROS map_server
format, trinary mode); ``play(...)`` runs one baseline episode on such a file and measures how
it ended. Run as a script, it prints the table of the docs' results page::

    python tests/realistic_maps.py > endings.md
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

WALL, FREE, UNKNOWN = 0, 254, 205


class Canvas:
    """A grey image of ``width × height`` metres at ``res`` metres per pixel, row 0 at the top;
    drawing is in metres with y up (the map's frame)."""

    def __init__(self, width: float, height: float, res: float, fill: int = WALL) -> None:
        self.res = res
        self.rows, self.cols = round(height / res), round(width / res)
        self.img = np.full((self.rows, self.cols), fill, dtype=np.uint8)
        ys = (self.rows - 1 - np.arange(self.rows) + 0.5) * res
        xs = (np.arange(self.cols) + 0.5) * res
        self.x, self.y = np.meshgrid(xs, ys)

    def rect(self, x0: float, y0: float, x1: float, y1: float, value: int) -> None:
        self.img[(self.x >= x0) & (self.x < x1) & (self.y >= y0) & (self.y < y1)] = value

    def box(self, cx: float, cy: float, w: float, h: float, angle_deg: float, value: int = WALL) -> None:
        """A rectangle ``w × h`` centred at ``(cx, cy)``, turned by ``angle_deg``."""
        a = np.radians(angle_deg)
        dx, dy = self.x - cx, self.y - cy
        u, v = dx * np.cos(a) + dy * np.sin(a), -dx * np.sin(a) + dy * np.cos(a)
        self.img[(np.abs(u) <= w / 2) & (np.abs(v) <= h / 2)] = value

    def band(self, x0: float, y0: float, x1: float, y1: float, thickness: float, value: int = WALL) -> None:
        """A straight wall from ``(x0, y0)`` to ``(x1, y1)``, ``thickness`` metres thick."""
        length = float(np.hypot(x1 - x0, y1 - y0))
        angle = float(np.degrees(np.arctan2(y1 - y0, x1 - x0)))
        self.box((x0 + x1) / 2, (y0 + y1) / 2, length, thickness, angle, value)


def wedges(res: float) -> np.ndarray:
    c = Canvas(10.0, 8.0, res)
    c.rect(0.2, 0.2, 9.8, 7.8, FREE)
    # A thick wall (0.3 m) slanted at 30° across the south-west corner.
    c.band(0.0, 2.2, 3.8, 0.0, 0.3)
    # Boxes turned against the east and north walls: their faces meet the walls at sharp angles.
    c.box(9.3, 4.0, 1.4, 0.6, 70.0)
    c.box(5.0, 7.35, 1.6, 0.5, 12.0)
    # A pillar and a box close to each other: a narrow wedge in the middle of the room.
    c.box(4.0, 3.5, 0.5, 0.5, 0.0)
    c.box(4.8, 3.9, 1.2, 0.4, 35.0)
    return c.img


def slits(res: float) -> np.ndarray:
    c = Canvas(14.0, 7.0, res)
    c.rect(0.2, 0.2, 6.9, 6.8, FREE)
    c.rect(7.1, 0.2, 13.8, 6.8, FREE)
    c.rect(6.8, 2.0, 7.2, 2.9, FREE)  # a 0.9 m door
    # A pocket in the north-east room's corner behind a wall with a slit 0.06 m wide.
    c.rect(10.5, 4.8, 10.65, 6.8, WALL)
    c.rect(10.5, 5.8, 10.65, 5.86, FREE)
    return c.img


def aisles(res: float, robot_radius: float = 0.2) -> np.ndarray:
    aisle = 2 * robot_radius + 0.25
    c = Canvas(12.0, 9.0, res)
    c.rect(0.2, 0.2, 11.8, 8.8, FREE)
    # Shelf rows 0.5 m deep, running north-south, with a cross aisle of 1.2 m in the middle.
    x = 1.5
    while x + 0.5 < 10.8:
        c.rect(x, 1.2, x + 0.5, 3.9, WALL)
        c.rect(x, 5.1, x + 0.5, 7.8, WALL)
        x += 0.5 + aisle
    return c.img


def slam(res: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    c = Canvas(16.0, 11.0, res, fill=UNKNOWN)
    c.rect(0.8, 0.8, 15.2, 10.2, WALL)
    c.rect(1.0, 1.0, 15.0, 10.0, FREE)
    # Interior walls with doors.
    c.rect(6.0, 1.0, 6.15, 10.0, WALL)
    c.rect(6.0, 3.0, 6.15, 4.0, FREE)
    c.rect(6.0, 7.2, 6.15, 8.2, FREE)
    c.rect(6.15, 5.5, 15.0, 5.65, WALL)
    c.rect(10.0, 5.5, 11.0, 5.65, FREE)
    c.box(3.0, 6.0, 1.0, 1.6, 8.0)
    # Ragged edges: free pixels beside a wall turn to wall (or wall beside free to free) at random.
    walls = c.img == WALL
    near = np.zeros_like(walls)
    near[1:] |= walls[:-1]
    near[:-1] |= walls[1:]
    near[:, 1:] |= walls[:, :-1]
    near[:, :-1] |= walls[:, 1:]
    ragged = near & (c.img == FREE) & (rng.random(walls.shape) < 0.35)
    c.img[ragged] = WALL
    # Unknown specks: small grey blobs in the free space (about one per 2 m²), 1–3 pixels wide.
    free = np.argwhere(c.img == FREE)
    specks = int(np.count_nonzero(c.img == FREE) * res * res / 2.0)
    for r, q in free[rng.choice(len(free), size=specks, replace=False)]:
        k = int(rng.integers(1, 4))
        patch = c.img[r : r + k, q : q + k]
        patch[patch == FREE] = UNKNOWN
    return c.img


DRAWINGS: dict[str, Callable[[float], np.ndarray]] = {"wedges": wedges, "slits": slits, "aisles": aisles, "slam": slam}


def write(folder: Path, name: str, res: float) -> Path:
    """Draw ``name`` at ``res`` metres per pixel into ``folder``; returns the YAML's path."""
    img = DRAWINGS[name](res)
    stem = f"{name}_{round(res * 1000):03d}mm"
    pgm = folder / f"{stem}.pgm"
    pgm.write_bytes(f"P5\n{img.shape[1]} {img.shape[0]}\n255\n".encode() + img.tobytes())
    yaml = folder / f"{stem}.yaml"
    yaml.write_text(
        f"image: {pgm.name}\nresolution: {res}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n"
    )
    return yaml


BUDGET = 6000

# (map, cell size): each plan at two to four of the resolutions real maps come in.
MAPS = [
    ("wedges", 0.025),
    ("wedges", 0.03),
    ("wedges", 0.05),
    ("wedges", 0.1),
    ("slits", 0.025),
    ("slits", 0.05),
    ("aisles", 0.025),
    ("aisles", 0.03),
    ("aisles", 0.05),
    ("slam", 0.03),
    ("slam", 0.05),
    ("slam", 0.1),
]
# (robots, agent, frontier model): every baseline that heads for a frontier until it is seen
# (the nearest frontier, utility A/dⁿ with n = 1 and 2, the exponential utility) alone and in
# teams of two and four, with the standard and the safe-region frontiers. One robot's nearest
# choice is NearestFrontier, the same decision as FrontierTeam's. The random frontier, the
# benchmark's lower reference, draws a new frontier every step and is not expected to finish.
BASELINES = ["nearest", "utility:1", "utility:2", "exponential"]
AGENTS = [
    (robots, "nearest_frontier" if (robots, agent) == (1, "nearest") else agent, model)
    for model in ("standard", "safe_region")
    for robots in (1, 2, 4)
    for agent in BASELINES
]


def play(path: Path, res: float, robots: int, agent_name: str, model: str, seed: int = 0) -> dict[str, Any]:
    """One episode on the map file ``path`` played at ``res`` metres per cell by ``robots``
    robots of the ``office`` scenario and a baseline, explored threshold off, ``BUDGET`` steps
    (see :func:`play_scenario`)."""
    overrides: dict[str, Any] = {
        "episode": {"explored_threshold": 0.0, "max_steps": BUDGET},
        "world": {"generator": "file", "map_file": str(path), "resolution": res},
        "robot": {"count": robots},
        "frontier": {"model": model},
        # The crop's pixels must be whole cells: 0.25 m at 0.05, 0.24 m at 0.03 and so on.
        "observation": {"crop_resolution": round(round(0.25 / res) * res, 6)},
    }
    return play_scenario("office", overrides, agent_name, seed, team=robots > 1)


def play_scenario(
    scenario: str, overrides: dict[str, Any], agent_name: str, seed: int, team: bool, options: dict[str, Any] | None = None
) -> dict[str, Any]:
    """One episode of ``scenario`` with ``overrides`` (the PettingZoo env when ``team``) played
    by a baseline (``nearest_frontier``, ``utility:n``, ``nearest``, ``exponential``, ``random``) from ``seed`` (reset with
    ``options``) to its end: how it ended, what it knew, how often robots touched walls or
    stood still (neither moving nor turning)."""
    import frontier_gym
    from frontier_gym.agents import FrontierTeam, NearestFrontier

    env: Any = frontier_gym.parallel_env(scenario, **overrides) if team else frontier_gym.make(scenario, **overrides)
    env.reset(seed=seed, options=options)
    sim = env.sim if team else env.unwrapped.sim
    if agent_name == "nearest_frontier":
        agent: Any = NearestFrontier(env)
    else:
        choice, n = agent_name.split(":") if ":" in agent_name else (agent_name, "1")
        agent = FrontierTeam(env, choice=choice, n=float(n), seed=seed)
    robots = sim.num_robots
    last = np.asarray(sim.poses())
    idle = np.zeros(robots, dtype=np.int64)
    parked = np.zeros(robots, dtype=np.int64)
    steps, terminated = 0, False
    while True:
        actions = agent.act()
        if team:
            _, _, terms, _, infos = env.step(actions)
            info = infos[env.possible_agents[0]]
            terminated, done = any(terms.values()), not env.agents
        else:
            _, _, terminated, truncated, info = env.step(actions)
            done = terminated or truncated
        steps += 1
        poses = np.asarray(sim.poses())
        moved = np.hypot(*(poses[:, :2] - last[:, :2]).T)
        turned = np.abs(np.angle(np.exp(1j * (poses[:, 2] - last[:, 2]))))
        idle += (moved < 1e-3) & (turned < 1e-3)
        parked += moved < 1e-3
        last = poses
        if done:
            break
    return {
        "terminated": bool(terminated),
        "end_reason": frontier_gym.END_REASONS[info["end_reason"]],
        "steps": steps,
        "explored": float(info["explored_fraction"]),
        "clusters_left": int(info["frontier_clusters"]),
        "collision_steps": int(np.sum(info["total_collisions"])),
        "idle_max": int(idle.max()),
        "parked_max": int(parked.max()),
        "robots": robots,
    }


def main() -> int:
    print("| map | m/cell | agent | robots | frontiers | ended by | steps | explored | clusters left | collisions | most idle | most parked |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as folder:
        for name, res in MAPS:
            path = write(Path(folder), name, res)
            for robots, agent, model in AGENTS:
                r = play(path, res, robots, agent, model)
                collisions = r["collision_steps"] / (r["steps"] * robots)
                print(
                    f"| {name} | {res} | {agent} | {robots} | {model} | {r['end_reason']} | {r['steps']} | "
                    f"{r['explored']:.4f} | {r['clusters_left']} | {collisions:.2%} | {r['idle_max'] / r['steps']:.1%} | "
                    f"{r['parked_max'] / r['steps']:.1%} |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
