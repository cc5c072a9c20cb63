"""Type stubs of ``frontier_gym._core``, the compiled Rust extension (pyo3 bindings in py/src/).

Grid arrays have shape ``(height, width)``: axis 0 is ``iy`` (south → north), axis 1 is ``ix``
(west → east). Images from :meth:`Simulator.render` are flipped so that north is up.
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Sequence
from typing import Any, Final, TypedDict, final

import numpy as np
import numpy.typing as npt
from typing_extensions import NotRequired

__version__: Final[str]
"""Version of the compiled crate (``CARGO_PKG_VERSION``)."""

__all__ = [
    "Simulator",
    "NearestFrontierPolicy",
    "VectorSimulator",
    "TeamPolicy",
    "builtin_scenarios",
    "scenario_text",
    "frontier_detectors",
    "scenario_robots",
    "validate_config",
    "save_png",
    "render_palette",
    "dataset_maps",
    "info_fields",
    "end_reasons",
    "config_schema",
    "ConfigError",
    "MapFileError",
    "ActionError",
    "StateError",
    "InternalError",
    "__version__",
]

# ---------------------------------------------------------------------------------------------
# Exceptions

class ConfigError(ValueError):
    """A scenario value is unknown, missing or out of range; the message names the field."""

class MapFileError(ValueError):
    """A map file is malformed, empty or too large."""

class ActionError(ValueError):
    """An action has the wrong shape, a non-finite value or an out-of-range index."""

class StateError(RuntimeError):
    """The call is not allowed now, e.g. step() before reset() or after the episode ended."""

class InternalError(RuntimeError):
    """A bug in the simulator (a Rust panic), caught at the boundary; reset the environment."""

# ---------------------------------------------------------------------------------------------
# Dicts returned by the simulator

class _Palette(TypedDict):
    """Colours of rendered images: the map's, by name, and one per robot."""

    legend: list[tuple[str, tuple[int, int, int]]]
    robots: list[tuple[int, int, int]]

class _Timings(TypedDict):
    """Wall-clock seconds of each stage of the last step (not deterministic)."""

    navigation: float
    physics: float
    lidar: float
    coverage: float
    frontier: float
    clusters: float
    total: float

class _StepInfo(TypedDict):
    """Metrics of the last reset or step."""

    explored_fraction: float
    """Known fraction of the explorable area (free space reachable from the spawn), in [0, 1]."""
    entropy: float
    """Total map entropy in bits."""
    information_gain: float
    """Entropy removed by the step in m² (the reward before penalties); 0 after reset."""
    robot_gains: list[float]
    """Gain of each robot's own scan in m² (scans applied in robot order); sums to
    ``information_gain``."""
    robot_rewards: NotRequired[list[float]]
    """After a step: each robot's own gain minus its penalties."""
    collisions: int
    """Robots in contact with a wall or another robot after this step."""
    total_collisions: int
    """Collisions summed over the episode."""
    path_length: float
    """Distance travelled since reset, metres, summed over robots."""
    overlap_area: float
    """Area observed by the scans of two or more distinct robots since reset, m² (0 for one
    robot); a scan observes the cells its replay into the belief touches."""
    overlap_fraction: float
    """``overlap_area`` as a fraction of the area observed by any robot (the known cells)."""
    frontier_cells: int
    frontier_clusters: int
    """Clusters with at least ``frontier.min_cluster_cells`` cells."""
    changed_cells: int
    """Cells whose log-odds the step changed."""
    merged_cells: int
    """Cell values changed by merging robots' maps this step (``map.sharing = "comm_range"``)."""
    step: int
    """Steps since reset."""
    end_reason: int
    """Why the episode ended in this step: 0 running, 1 no frontier left, 2 explored threshold
    reached, 3 step budget (truncated); names in :func:`end_reasons` (``frontier_gym.END_REASONS``).
    No frontier left wins when both terminations hold in the same step."""

class _Observation(TypedDict):
    """Fresh arrays of one robot's observation (shapes: :meth:`Simulator.observation_shape`)."""

    map: npt.NDArray[np.uint8]
    """``(C, S, S)`` ego-centric crop of the belief map."""
    global_map: npt.NDArray[np.uint8]
    """``(C, G, G)`` the whole belief map downsampled."""
    frontiers: npt.NDArray[np.float32]
    """``(K, F)`` features of the K nearest frontier clusters, zero rows after the last."""
    state: npt.NDArray[np.float32]
    """``(D,)`` robot state."""

class _FieldSpec(TypedDict):
    """One robot's action, an observation array or an info field of :meth:`Simulator.layout`."""

    kind: str
    """``"action"``, ``"observation"`` or ``"info"``."""
    name: str
    dtype: str
    """numpy dtype name: ``uint8``, ``float32``, ``float64`` or ``int64``."""
    shape: tuple[int, ...]
    """One robot's array; ``()`` for a scalar info field, ``(robots,)`` for a per-robot one."""
    low: float
    high: float
    """Bounds of the values (infinite where unbounded)."""
    per_robot: bool
    step_only: bool
    """Only in the info of a step, not of a reset (0 in the vector buffers after a reset)."""
    doc: str

class _ObservationShape(TypedDict):
    map: tuple[int, int, int]
    global_map: tuple[int, int, int]
    frontiers: tuple[int, int]
    state: tuple[int]

class _FrontierCluster(TypedDict):
    """One 8-connected component of frontier cells."""

    cells: npt.NDArray[np.int64]
    """``(n, 2)`` rows ``[ix, iy]``."""
    length: float
    """Metres."""
    centroid: tuple[float, float]
    """``(x, y)`` in metres."""
    goal: tuple[float, float]
    """``(x, y)`` in metres of the representative goal cell's centre."""
    goal_cell: tuple[int, int]
    """``(ix, iy)`` of the free cell next to the cluster nearest its centroid."""
    gain: float
    """Information-gain estimate A(f) in m²."""

# ---------------------------------------------------------------------------------------------
# Classes

@final
class Simulator:
    """One environment's simulator: world, robots, belief map, frontiers.

    Arrays of cells have shape `(height, width)`: axis 0 is `iy` (south → north), axis 1 is
    `ix` (west → east); images from `render` are flipped so that north is up.
    """

    def __new__(cls, config: str = "office", overrides: dict[str, Any] | None = None) -> Simulator:
        ...

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickling: the configuration and the current episode's log (its reset and actions).
        Unpickling builds a simulator of that configuration and replays the log, so a copy of a
        running episode continues exactly as the original would (the simulator is
        deterministic); a copy taken before any reset is a fresh simulator.
        """

    def reset(self, seed: int, map_file: str | os.PathLike[str] | None = None) -> None:
        """Start an episode from `seed`; on the map file `map_file` when given (ROS YAML, PGM or
        PNG, resampled to `world.resolution`; relative to the working folder), else on the
        scenario's world.
        """

    @property
    def episode_seed(self) -> int | None:
        """The seed of the current episode's reset, or None before the first reset."""

    @property
    def map_file(self) -> pathlib.Path | None:
        """The map file the current world was loaded from, or None for a generated world."""

    def skipped_maps(self) -> list[tuple[pathlib.Path, str]]:
        """The maps of the dataset folder skipped because they did not load
        (`world.skip_bad_maps = true`; `--skip-bad-maps`): `(path, error)` pairs in the order
        they were met, each map once; empty otherwise.
        """

    def save_world(self, yaml_path: str | os.PathLike[str]) -> None:
        """Write the current ground truth as a ROS `map_server` map: the YAML at `yaml_path` and
        the PGM beside it (same name, `.pgm`), trinary, at the world's resolution and origin.
        """

    def step(self, actions: npt.ArrayLike, one_robot: bool = False) -> tuple[float, bool, bool, _StepInfo]:
        """Step with one action per robot in the action mode: `(robots, 2)` numbers in [-1, 1]
        for `velocity` and `waypoint` (clipped), `(robots,)` integers for `discrete` and
        `frontier`; with `one_robot` (one-robot scenarios only), robot 0's action alone:
        `(2,)` or one integer. Returns `(reward, terminated, truncated, info)`.
        """

    def check_action(self, action: npt.ArrayLike) -> None:
        """Check one robot's action as `step` would, without stepping: an `ActionError` (naming
        what is wrong and what is allowed) for an action `step` refuses. For callers that
        collect actions one robot at a time, such as the AEC form of the `PettingZoo` env.
        """

    def layout(self) -> list[_FieldSpec]:
        """One robot's action, the observation arrays and the info fields of this configuration:
        a list of dicts with `kind` (`"action"`, first, then `"observation"` and `"info"`),
        `name`, `dtype` (numpy name), `shape`, `low`, `high`, `per_robot`, `step_only` and `doc`.
        """

    def action_mask(self, robot: int = 0) -> npt.NDArray[np.bool_]:
        """Which `frontier` actions of `robot` select a cluster: bool `(K,)`, false for the empty
        rows of its frontier table (what `MaskablePPO`'s `action_masks` wants).
        """

    def observe(self, robot: int = 0) -> _Observation:
        """Observation of `robot`: dict of fresh arrays `map`, `global_map`, `frontiers`, `state`."""

    def observation_shape(self) -> _ObservationShape:
        """Shapes of the observation arrays, as a dict of tuples."""

    def info(self) -> _StepInfo:
        """Info of the last reset or step (same keys as `step` returns)."""

    def timings(self) -> _Timings:
        """Wall-clock seconds of each stage of the last step: `navigation`, `physics`, `lidar`, `coverage`,
        `frontier`, `clusters`, `total` (kept out of `info`, which replays bit for bit).
        """

    def belief_logodds(self, robot: int = 0) -> npt.NDArray[np.int16]:
        """Log-odds per cell of `robot`'s map (the team's map when robots share one), int16
        `(height, width)`, in units of 1/128 nat; -32768 = unknown.
        """

    def belief_probability(self, robot: int = 0) -> npt.NDArray[np.float32]:
        """Occupancy probability per cell of `robot`'s map, float32 `(height, width)`; 0.5 for
        unknown cells.
        """

    def cell_states(self, robot: int = 0) -> npt.NDArray[np.uint8]:
        """Cell states of `robot`'s map, uint8 `(height, width)`: 0 unknown, 1 free, 2 occupied,
        3 uncertain.
        """

    def cell_state_windows(self, points: Sequence[tuple[float, float]], side: int, robot: int = 0) -> npt.NDArray[np.uint8]:
        """Cell states (as `cell_states`) of `robot`'s map in a `side` × `side` window around each
        of `points` (`(x, y)` in metres), uint8 `(len(points), side, side)`: the window of a point
        in cell `(ix, iy)` (clamped to the map) covers rows `iy - side/2 …` and columns
        `ix - side/2 …`; cells beyond the map are unknown (0). `O(points × side²)`, whatever the
        map's size: for agents that read the belief around a few goals every step.
        """

    def cell_state_fractions(
        self, points: Sequence[tuple[float, float]], blocks: int, block: int, robot: int = 0
    ) -> npt.NDArray[np.float32]:
        """The windows of `cell_state_windows` (side `blocks · block` cells) pooled to blocks:
        float32 `(len(points), 4, blocks, blocks)`, entry `[k, s, i, j]` the fraction of block
        `(i, j)`'s `block` × `block` cells that are in state `s` (0 unknown, 1 free, 2 occupied,
        3 uncertain; cells beyond the map unknown). What a learned gain reads around each goal,
        without handing the cells to Python: `O(points × (blocks · block)²)`.
        """

    def safe_region_states(self, robot: int = 0) -> npt.NDArray[np.uint8] | None:
        """Cell states of `robot`'s safe-region grid (`frontier.model = "safe_region"`: the scans
        cut at `frontier.safe_range`, on which the frontiers are found), as `cell_states`; None
        with the standard model.
        """

    def ground_truth(self) -> npt.NDArray[np.bool_]:
        """Ground-truth occupancy, bool `(height, width)`."""

    def region_labels(self) -> npt.NDArray[np.uint8] | None:
        """Region label per cell, uint8 `(height, width)`: 0 wall, 1 lobby, 2 corridor, 3 room; None
        for worlds without labels (only the hotel and warehouse generators make them).
        """

    def explorable(self) -> npt.NDArray[np.bool_]:
        """Explorable cells (the free cells the lidar observes from the poses a robot reaches from the
        spawn), bool `(height, width)`."""

    def revealed_area(self, points: Sequence[tuple[float, float]] | npt.ArrayLike, robot: int = 0) -> npt.NDArray[np.float64]:
        """Privileged: for each of `points` (`(x, y)` pairs in metres, e.g. the clusters' goals),
        the area in m² of the cells unknown on `robot`'s map that a full turn of the lidar there
        would observe in the ground truth (each beam up to its range and the first wall). Reads
        the truth, so it is for teachers and analysis, never for what a policy observes.
        """

    def frontier_cells(self, robot: int = 0) -> npt.NDArray[np.int64]:
        """Frontier cells of `robot`'s map as int64 `(n, 2)` rows `[ix, iy]`, ascending by flat
        index.
        """

    def frontier_clusters(self, robot: int = 0) -> list[_FrontierCluster]:
        """Frontier clusters of `robot`'s map, ordered by smallest cell index: list of dicts with
        `cells` (n, 2), `length` (m), `centroid`, `goal` (x, y in m), `goal_cell` (ix, iy) and
        `gain` (m²).
        """

    def frontier_rows(self, robot: int = 0) -> list[int]:
        """The clusters behind the rows of `robot`'s frontier table, as indices into
        `frontier_clusters(robot)`: nearest goal first (Euclidean), ties to the lower index, at
        most `max_frontiers` (row `k` of the observation's `frontiers` is cluster `rows[k]`).
        """

    def poses(self) -> npt.NDArray[np.float64]:
        """Robot poses, float64 `(robots, 3)`: x, y in metres, theta in radians."""

    def estimated_poses(self) -> npt.NDArray[np.float64]:
        """The poses the robots' last scans were mapped from, float64 `(robots, 3)`: the true
        poses plus the `pose_noise` error (equal to `poses()` when it is off).
        """

    def scan(
        self, robot: int = 0
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """Last scan of `robot`: `(ranges float32, angles float64 relative to the heading,
        returned bool)`.
        """

    def render(
        self, show_truth: bool = False, show_scan: bool = True, max_side: int = 800
    ) -> npt.NDArray[np.uint8]:
        """RGB image uint8 `(h, w, 3)`, north up (robot 0's map when each robot keeps one)."""

    def recompute_entropy(self, robot: int = 0) -> float:
        """Total entropy of `robot`'s map recomputed from every cell, in bits (O(map); for checks)."""

    def map_entropy(self, robot: int = 0) -> float:
        """Total entropy of `robot`'s map as maintained incrementally, in bits."""

    @property
    def entropy_at_reset(self) -> float:
        """Entropy right after the last reset, in bits."""

    def reference_frontier_cells(self, robot: int = 0) -> npt.NDArray[np.int64]:
        """Frontier cells of `robot`'s map by the definition, scanning the whole map: `(n, 2)` like
        `frontier_cells` (O(map); the oracle for tests).
        """

    @property
    def map_sharing(self) -> str:
        """`"team"`, `"individual"` or `"comm_range"` (`map.sharing`; one robot always has one
        map, reported as `"team"`).
        """

    @property
    def config_toml(self) -> str:
        """The effective configuration as TOML text."""
    @property
    def name(self) -> str:
        """Scenario name."""
    @property
    def action_mode(self) -> str:
        """`"velocity"`, `"discrete"`, `"frontier"` or `"waypoint"`."""
    @property
    def max_frontiers(self) -> int:
        """Rows K of the frontier table: the size of the `frontier` action space."""
    @property
    def discrete_actions(self) -> tuple[str, ...]:
        """Names of the discrete actions, in index order."""
    @property
    def num_robots(self) -> int:
        """Number of robots."""
    @property
    def shape(self) -> tuple[int, int]:
        """`(height, width)` of the grid in cells."""
    @property
    def resolution(self) -> float:
        """Cell side in metres."""
    @property
    def origin(self) -> tuple[float, float]:
        """World position `(x, y)` of the lower-left corner of cell (0, 0)."""
    @property
    def max_steps(self) -> int:
        """`episode.max_steps`."""
    @property
    def detector(self) -> str:
        """Frontier detector backend name (`frontier.detector`)."""
    @property
    def frontier_model(self) -> str:
        """Frontier model name (`frontier.model`: `standard` or `safe_region`)."""
    @property
    def done(self) -> bool:
        """Whether the episode has ended."""

@final
class NearestFrontierPolicy:
    """The nearest-frontier baseline (Yamauchi) for one robot: the team policy's nearest choice,
    re-planned every step."""

    def __new__(cls) -> NearestFrontierPolicy: ...
    def act(self, sim: Simulator, robot: int = 0) -> npt.NDArray[np.float64] | int:
        """The action for `robot` in `sim`'s action mode: float64 `(2,)` for velocity and
        waypoint, an int for discrete and frontier.
        """

    def last_path(self) -> npt.NDArray[np.float64]:
        """The path of the last decision, float64 `(n, 2)` block centres in metres."""

    @property
    def given_up(self) -> int:
        """Goals given up in this episode: reached without the frontier going away, or no
        progress towards them for a bounded number of steps.
        """

@final
class TeamPolicy:
    """Team baselines: every step, frontier clusters assigned to robots and followed along planned
    paths. `choice`: `"utility"` (Visser & Slamet's Algorithm 1 with `A/d^n`), `"exponential"`
    (`A·e^(−λd)`), `"nearest"` (Yamauchi) or `"random"` (seeded); `reassign`: `"every_step"`
    (default) or `"on_arrival"` (a robot keeps its frontier until it reaches it or it vanishes);
    `hysteresis`: re-assigning every step, keep the current frontier unless another one's
    utility is more than this fraction higher; `gain`: `"estimate"` (each cluster's A(f),
    default) or `"revealed"` (privileged: the area a visit to its goal would truly reveal,
    `Simulator.revealed_area`, read from the ground truth; a teacher, not a baseline);
    `share_frontiers`: with the utility choices, robots left without a frontier (more robots
    than frontiers) are assigned again among all of them (default), not left idle as
    Algorithm 1 is published; `record_costs`: each decision also records every robot's route
    cost to every cluster, for `path_costs` (it changes no decision).
    """

    def __new__(
        cls,
        choice: str = "utility",
        n: float = 1.0,
        lam: float = 0.5,
        seed: int = 0,
        reassign: str = "every_step",
        hysteresis: float = 0.0,
        gain: str = "estimate",
        share_frontiers: bool = True,
        record_costs: bool = False,
    ) -> TeamPolicy: ...
    def act(self, sim: Simulator, gains: Sequence[float] | None = None) -> npt.NDArray[np.float64] | npt.NDArray[np.int64]:
        """One action per robot in `sim`'s action mode: float64 `(robots, 2)` for velocity and
        waypoint, int64 `(robots,)` for discrete and frontier.

        `gains`: one value per frontier cluster of the team map (`sim.frontier_clusters()`, in
        its order), replacing each cluster's A(f) in the utility (a learned gain, or a
        privileged teacher's `sim.revealed_area` of the goals); None: the clusters' own.
        """

    def last_assignment(self) -> list[int | None]:
        """The cluster index (into `Simulator.frontier_clusters()`) of each robot at the last
        decision, or None.
        """

    @property
    def given_up(self) -> int:
        """Goals given up in this episode: no progress towards them for a bounded number of steps."""

    def path_costs(self, robot: int = 0) -> list[float | None]:
        """With `record_costs = True`: the route cost (m, the utility's d) from `robot` to each frontier
        cluster of its map at the last decision, in `Simulator.frontier_clusters(robot)`
        order; None where it reaches none. Empty before a recorded decision.
        """

class _VectorBuffers(TypedDict):
    """The batch's output arrays (the same objects every call)."""

    map: npt.NDArray[np.uint8]
    global_map: npt.NDArray[np.uint8]
    frontiers: npt.NDArray[np.float32]
    state: npt.NDArray[np.float32]
    reward: npt.NDArray[np.float64]
    terminated: npt.NDArray[np.bool_]
    truncated: npt.NDArray[np.bool_]
    info: dict[str, npt.NDArray[Any]]
    """One array per info field of :meth:`VectorSimulator.layout`: ``(n,)``, or
    ``(n, robots)`` for per-robot fields; float64 or int64 as the layout says."""

@final
class VectorSimulator:
    """Many single-robot worlds stepped in parallel in Rust, with the GIL released, into numpy
    buffers allocated once (`buffers()` returns the same arrays every call).
    """

    def __new__(
        cls,
        config: str = "office",
        num_envs: int = 1,
        threads: int = 0,
        overrides: dict[str, Any] | None = None,
    ) -> VectorSimulator: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickling: the configuration, the number of worlds and threads. A copy is a fresh
        `VectorSimulator` of the same worlds (reset it); unlike `Simulator`, running episodes are
        not carried over.
        """

    def buffers(self) -> _VectorBuffers:
        """The output arrays: `map`, `global_map`, `frontiers`, `state`, `reward`, `terminated`,
        `truncated`, and `info`, a dict of one array per info field of `layout()` (`(n,)`, or
        `(n, robots)` for per-robot fields). Overwritten by every call.
        """

    def layout(self) -> list[_FieldSpec]:
        """The action, observation arrays and info fields of one world (see `Simulator.layout`)."""

    def skipped_maps(self) -> list[tuple[pathlib.Path, str]]:
        """The maps of the dataset folder any world skipped because they did not load
        (`world.skip_bad_maps`): `(path, error)` pairs, each map once, by world then in the
        order met (see `Simulator.skipped_maps`).
        """

    @property
    def num_envs(self) -> int:
        """Number of worlds."""
    @property
    def threads(self) -> int:
        """Threads the worlds are stepped on."""
    @property
    def action_mode(self) -> str:
        """`"velocity"`, `"discrete"`, `"frontier"` or `"waypoint"`."""
    @property
    def max_frontiers(self) -> int:
        """Rows K of the frontier table: the size of the `frontier` action space."""
    @property
    def discrete_actions(self) -> tuple[str, ...]:
        """Names of the discrete actions, in index order."""
    def step(
        self,
        actions: npt.ArrayLike,
        reset_seeds: npt.NDArray[np.uint64] | None = None,
        reset_mask: npt.NDArray[np.bool_] | None = None,
        skip_mask: npt.NDArray[np.bool_] | None = None,
    ) -> None:
        """One call for all worlds: world `i` steps with `actions[i]` (one action per world in
        the action mode, as `Simulator.step` takes per robot), except where `reset_mask[i]`
        (then it starts an episode from `reset_seeds[i]`, uint64, and its action is ignored)
        or `skip_mask[i]` (left alone, its rows not written). Masks are bool `(n,)`.
        """

    def reset(self, seeds: npt.NDArray[np.uint64], mask: npt.NDArray[np.bool_] | None = None) -> None:
        """Start new episodes: world `i` from `seeds[i]` (uint64 `(n,)`, any value in
        [0, 2**64)) where `mask[i]` (bool `(n,)`; default: every world); the others are left
        alone.
        """

    def action_masks(self) -> npt.NDArray[np.bool_]:
        """The `frontier` action masks of every world: bool `(n, K)` (see
        `Simulator.action_mask`); all false for a world that needs a reset.
        """

    def render(self, i: int, show_truth: bool = False) -> npt.NDArray[np.uint8]:
        """RGB image uint8 `(h, w, 3)` of world `i`, north up."""

# ---------------------------------------------------------------------------------------------
# Functions

def builtin_scenarios() -> list[str]:
    """Names of the shipped scenarios, the default first."""

def frontier_detectors(exact_only: bool = False) -> list[str]:
    """Names of the frontier detector backends (values of `frontier.detector`); with
    `exact_only`, only those whose cells always equal the definition.
    """

def scenario_robots(config: str) -> int:
    """Number of robots of a scenario (name or path), without building its world."""

def scenario_text(name: str) -> str:
    """The TOML text of a shipped scenario."""

def validate_config(config: str = "office", overrides: dict[str, Any] | None = None) -> str:
    """Validate a scenario (name or path) with overrides; returns the effective TOML text."""

def info_fields() -> list[_FieldSpec]:
    """The info fields of every configuration, as `Simulator.layout()` lists them, with shape
    `()` for scalars and `(1,)` standing for "one per robot" (see `per_robot`).
    """

def end_reasons() -> list[str]:
    """The names of the `end_reason` info field's codes, indexed by code: `"running"` (0),
    `"no_frontier_left"` (1), `"explored_threshold"` (2), `"budget"` (3, truncated).
    `frontier_gym.END_REASONS` holds them as a tuple.
    """

class _ConfigKey(TypedDict):
    """One key of a scenario file, as :func:`config_schema` lists it."""

    path: str
    """Dotted path: ``"lidar.beams"``, ``"world.rooms.door_width"``."""
    type: str
    """``"integer"``, ``"float"``, ``"bool"``, ``"string"``, ``"path"``, ``"list"`` or ``"enum"``."""
    default: Any
    """The value used when the key is not given; None when it has none."""
    range: str
    """Allowed values in interval notation (``"[1, 8192]"``, ``"(0, 5]"``), then rules across keys."""
    unit: str
    doc: str
    choices: NotRequired[list[str]]
    """The allowed strings of an enum."""

def config_schema() -> list[_ConfigKey]:
    """Every key a scenario file accepts, one dict per key in file order (`name`, `[world]` and
    every generator's table, `[robot]` … `[action]`): `path` (dotted, `"lidar.beams"`), `type`
    (`"integer"`, `"float"`, `"bool"`, `"string"`, `"path"`, `"list"` or `"enum"`), `default`
    (the value used when the key is not given; None when it has none), `range` (the allowed
    values in interval notation, bounds that depend on other keys named by them, then rules
    across keys in words; `""` when any value of the type is allowed), `unit` (`"m"`, `"m/s"`,
    … or `""`), `doc` (one line) and, for enums, `choices` (the allowed strings). The ranges
    are the ones `validate_config` checks.
    """

def dataset_maps(map_dir: str | os.PathLike[str], split: str = "all", test_fraction: float = ..., skip_bad_maps: bool = False) -> list[str]:
    """The map files of `split` (`"all"`, `"train"`, `"test"`) in the dataset folder `map_dir`,
    file names sorted, as `world.generator = "dataset"` draws from them (split by the FNV-1a
    hash of the file name against `test_fraction`). `skip_bad_maps`: a YAML whose image cannot
    be read is listed (to be skipped when played) instead of an error.
    """

def render_palette() -> _Palette:
    """The colours of `render`: `{"legend": [(name, (r, g, b)), ...], "robots": [(r, g, b), ...]}`
    (robot `i` has `robots[i % len(robots)]`).
    """

def save_png(path: str | os.PathLike[str], image: npt.NDArray[np.uint8]) -> None:
    """Write an RGB uint8 `(h, w, 3)` array as PNG."""
