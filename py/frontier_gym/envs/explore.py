"""The single-robot exploration environment."""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym
import numpy as np

from frontier_gym._core import ConfigError, Simulator, StateError, info_fields
from frontier_gym.core.actions import action_space_for, check_action_types
from frontier_gym.core.formats import ObservationFormat
from frontier_gym.core.notices import report_skipped_maps
from frontier_gym.core.rendering import render_env, window_for
from frontier_gym.core.spec import (
    check_flag,
    check_overrides,
    check_render_mode,
    check_seed,
    observation_space_for,
    parameters_of,
    per_robot_arrays,
    reset_map_file,
    spec_with_max_steps,
    with_max_steps,
)

ObsType = dict[str, np.ndarray]


class ExploreEnv(gym.Env[ObsType, Any]):
    """Explore an unknown 2D world with one lidar robot; reward is the information gained.

    ## Description

    A disc robot with differential drive and a 2D lidar explores a world it has never seen
    (rooms and corridors, caves, an open field, or a map file). Every step the lidar's beams
    update a log-odds occupancy map; frontiers (unknown cells next to known free space) are
    detected in real time and grouped into clusters. Everything the agent sees comes from this
    belief map, never from the ground truth.

    ## Action Space

    ``action.mode = "velocity"`` (default): ``Box(-1, 1, (2,), float32)``, the forward speed and
    the turn rate as fractions of ``robot.max_linear_speed`` and ``robot.max_angular_speed``.
    Values outside [-1, 1] are clipped; NaN or a wrong shape raises :class:`ActionError`.

    ``action.mode = "discrete"``: ``Discrete(5)``: 0 forward, 1 forward-left, 2 forward-right,
    3 turn left in place, 4 turn right in place.

    ``action.mode = "frontier"``: ``Discrete(K)`` (``K = observation.max_frontiers``), a row of
    the observation's frontier table: the built-in navigator plans a path on the belief map to
    that cluster's goal and follows it for this step (choose again next step: re-assignment on
    every step). Rows past the last cluster turn the robot in place; :meth:`action_masks`
    tells which rows hold a cluster (what ``sb3_contrib.MaskablePPO`` reads).

    ``action.mode = "waypoint"``: ``Box(-1, 1, (2,), float32)``, a point in the robot's frame
    (x ahead, y to the left) as fractions of the lidar range; the navigator drives towards the
    reachable place nearest to it for this step.

    ## Observation Space

    A ``Dict``:

    - ``map``: ``uint8 (5, S, S)``, an ego-centric crop of the belief map centred on the robot
      (axis 1 south → north, axis 2 west → east), each pixel a block of
      ``observation.crop_resolution`` metres. Channels: free fraction, occupied, unknown
      fraction, frontier, robots. Off the map reads as occupied.
    - ``global_map``: ``uint8 (5, G, G)``, the whole map downsampled, same channels.
    - ``frontiers``: ``float32 (K, 8)``, one row per frontier cluster, nearest first:
      ``valid, goal_dx, goal_dy, goal_distance, length, gain, centroid_dx, centroid_dy``
      (robot frame, divided by the lidar range R; gain divided by πR²), zero rows after the last;
      ``(K, 9)`` with ``observation.previous_goal`` (frontier mode): a last column ``previous``,
      1 in the row of the goal the last action drove to (within 1 m). With
      ``observation.teammate_goals`` (frontier mode, a team's
      :class:`~frontier_gym.envs.parallel.ExploreParallelEnv`) one more last column
      ``teammate``: ``1 − d/R`` for the nearest goal a teammate's last action drove to, at ``d``
      metres from the row's goal, 0 beyond R or with no teammate goal.
    - ``state``: ``float32 (8,)``: ``cos θ, sin θ, v, ω, x, y, collided, elapsed``.

    ## Rewards

    The information gain of the step: the drop of the map's entropy, in m² of certainty (bits ×
    cell area, so the scale does not depend on the resolution). Optional penalties, off by
    default: ``reward.collision_penalty`` per step in contact, ``reward.time_penalty`` per step.
    The rewards of an episode sum to the entropy removed since ``reset``.

    ## Starting State

    A pose drawn uniformly among free poses with ``robot.spawn_clearance`` (or the configured
    pose); on map files and map folders in the largest region a robot of ``robot.radius`` can
    move in (``robot.spawn_region``). The first scan is taken at reset, so the first observation
    already shows a map.

    ## Episode End

    Terminated when no frontier cluster a robot can still learn from is left (none borders an
    unknown cell of the explorable area: the free cells the lidar observes from the poses a
    robot of ``robot.radius`` reaches) or the known fraction of the explorable area reaches
    ``episode.explored_threshold`` (0 turns the threshold off). Truncated after ``episode.max_steps``. ``info["end_reason"]`` says which: 0
    running, 1 no frontier left, 2 explored threshold, 3 step budget (names:
    ``frontier_gym.END_REASONS``); no frontier left wins when both terminations hold in the same
    step. Stepping a finished episode raises :class:`StateError`.

    ## Arguments

    ``ExploreEnv(config="office", render_mode=None, show_truth=False, info_timings=False,
    observation_format="dict", max_episode_steps=None, **overrides)``:
    ``config`` is a shipped scenario (``frontier_gym.builtin_scenarios()``) or a path to a TOML
    file; ``overrides`` are nested dicts named after its tables, e.g. ``lidar={"beams": 180}``
    (any other keyword is an :class:`UnexpectedArgumentError`, a ``TypeError``).
    ``observation_format`` is ``"dict"`` (above), ``"channels_last"`` (the same ``Dict``, images
    ``(S, S, C)``), ``"image"`` (``Box`` uint8 ``(S, S, C)``: the crop alone) or ``"flat"``
    (``Box`` float32: ``gymnasium.spaces.flatten`` of the ``Dict``); see
    :mod:`frontier_gym.core.formats`. ``max_episode_steps`` is ``episode.max_steps``; ``env.spec``
    (after ``gymnasium.make``) reports it as ``max_episode_steps``. Seeds are integers in
    [0, 2**64).
    ``render_mode="rgb_array"`` renders the belief map, frontiers, lidar and robot with its
    path and goal, under a title bar (scenario, seed, step, explored %) and above a legend;
    ``"human"`` shows the same in a pygame window, opened at the first ``render()`` (where no
    display or no pygame exists, that call warns once and frames are not shown, so the env
    builds and passes ``check_env`` headless); ``show_truth`` also draws the walls not seen yet. ``info_timings=True`` adds
    ``info["timings"]``, the wall-clock seconds of each stage of the step (physics, lidar,
    reward, frontier, clusters, total); it is off by default because wall-clock times differ
    between identical runs, and the rest of ``info`` replays bit for bit.

    ## Info

    The info fields of ``Simulator.layout()`` (``kind == "info"``), listed below; per-robot
    fields are float64 arrays ``(1,)`` (a ``SyncVectorEnv`` stacks them to ``(num_envs, 1)``,
    as :class:`~frontier_gym.envs.vector.ExploreVectorEnv` reports them), ``robot_rewards`` only
    after a step. Timings stay out (see
    ``info_timings``).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        config: str = "office",
        render_mode: str | None = None,
        show_truth: bool = False,
        info_timings: bool = False,
        observation_format: str = "dict",
        max_episode_steps: int | None = None,
        **overrides: Any,
    ) -> None:
        check_overrides("ExploreEnv", overrides, parameters_of(ExploreEnv.__init__))
        overrides = with_max_steps(dict(overrides), max_episode_steps)
        render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self._args = (str(config), dict(overrides))
        self._sim = Simulator(str(config), overrides or None)
        if self._sim.num_robots != 1:
            raise ConfigError(
                f"invalid config field `robot.count`: ExploreEnv drives one robot, got "
                f"{self._sim.num_robots}; use frontier_gym.parallel_env for several"
            )
        self.render_mode = render_mode
        self.show_truth = check_flag(show_truth, "show_truth")
        self.info_timings = check_flag(info_timings, "info_timings")
        self._window = window_for(render_mode, self._sim, self.metadata["render_fps"])
        self._format = ObservationFormat(observation_format, observation_space_for(self._sim.layout()))
        self.observation_format = self._format.name
        self.observation_space = self._format.space
        self.action_mode = self._sim.action_mode
        self.action_space = action_space_for(self._sim.layout())

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        if seed is not None:
            seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is not None:
            episode_seed = seed
        else:
            episode_seed = int(self.np_random.integers(0, 2**63))
        self._sim.reset(episode_seed, reset_map_file(options))
        report_skipped_maps(self._sim.skipped_maps())
        return self._format(self._sim.observe(0)), self._info()

    def step(self, action: Any) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        check_action_types(action, self.action_mode, int(getattr(self.action_space, "n", 0)))
        reward, terminated, truncated, step_info = self._sim.step(action, one_robot=True)
        info = per_robot_arrays(cast("dict[str, Any]", step_info))
        if self.info_timings:
            info["timings"] = self._sim.timings()
        return self._format(self._sim.observe(0)), float(reward), terminated, truncated, info

    @property
    def spec(self) -> Any:
        """The Gymnasium ``EnvSpec`` (set by ``gymnasium.make``); its ``max_episode_steps`` is
        the scenario's ``episode.max_steps`` unless the registration or ``make`` set one."""
        return getattr(self, "_spec", None)

    @spec.setter
    def spec(self, value: Any) -> None:
        self._spec = spec_with_max_steps(value, self._sim.max_steps)

    def _info(self) -> dict[str, Any]:
        info = per_robot_arrays(cast("dict[str, Any]", self._sim.info()))
        if self.info_timings:
            info["timings"] = self._sim.timings()
        return info

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the map with a title (scenario, seed, step, explored %) and a legend
        (:func:`frontier_gym.core.rendering.annotated_frame`); ``human``: the same in a window."""
        return render_env(self.render_mode, self._sim, self._window, self.show_truth)

    def close(self) -> None:
        window = getattr(self, "_window", None)
        if window is not None:
            window.close()
        super().close()

    def action_masks(self) -> np.ndarray:
        """bool ``(K,)``: which ``frontier`` actions select a frontier cluster (the rows of the
        frontier table that hold one). Meaningful in every mode; MaskablePPO calls it."""
        return self._sim.action_mask(0)

    # -- read access -----------------------------------------------------------------------

    @property
    def map_file(self) -> str | None:
        """The map file of the current episode (a ``map_file`` world, a dataset's map or
        ``reset(options={"map_file": ...})``), or None for a generated world."""
        path = self._sim.map_file
        return None if path is None else str(path)

    @property
    def sim(self) -> Simulator:
        """The Rust simulator (read access to maps, frontiers, poses, scans)."""
        return self._sim

    def belief_logodds(self) -> np.ndarray:
        """int16 ``(H, W)`` log-odds in 1/128 nat, -32768 = unknown; axis 0 is y (south → north)."""
        return self._sim.belief_logodds()

    def belief_probability(self) -> np.ndarray:
        """float32 ``(H, W)`` occupancy probability, 0.5 for unknown cells."""
        return self._sim.belief_probability()

    def cell_states(self) -> np.ndarray:
        """uint8 ``(H, W)``: 0 unknown, 1 free, 2 occupied, 3 uncertain."""
        return self._sim.cell_states()

    def ground_truth(self) -> np.ndarray:
        """bool ``(H, W)`` true occupancy of the current world."""
        return self._sim.ground_truth()

    def frontier_cells(self) -> np.ndarray:
        """int64 ``(n, 2)`` frontier cells ``[ix, iy]``."""
        return self._sim.frontier_cells()

    def frontier_clusters(self) -> list[dict[str, Any]]:
        """Frontier clusters with ``cells``, ``length``, ``centroid``, ``goal``, ``gain``."""
        return cast("list[dict[str, Any]]", self._sim.frontier_clusters())  # plain dicts at runtime

    def robot_pose(self) -> np.ndarray:
        """float64 ``(3,)``: x, y (m), theta (rad)."""
        poses = self._sim.poses()
        if len(poses) == 0:
            raise StateError("robot_pose() needs an episode: call reset() first")
        return poses[0]

    # -- pickling: a copy continues the episode exactly (the simulator replays its log) -----

    def __getstate__(self) -> dict[str, Any]:
        return {
            "args": self._args,
            "render_mode": self.render_mode,
            "show_truth": self.show_truth,
            "info_timings": self.info_timings,
            "observation_format": self.observation_format,
            "sim": self._sim,
            "np_random": self._np_random,
            "np_random_seed": getattr(self, "_np_random_seed", None),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        config, overrides = state["args"]
        type(self).__init__(
            self,
            config,
            render_mode=state["render_mode"],
            show_truth=state["show_truth"],
            info_timings=state.get("info_timings", False),
            observation_format=state.get("observation_format", "dict"),
            **overrides,
        )
        if "sim" in state:
            self._sim = state["sim"]
            self._np_random = state["np_random"]
            self._np_random_seed = state.get("np_random_seed")


def _info_doc() -> str:
    """The info fields of the layout, one line each, for the docstrings."""
    lines = []
    for f in info_fields():
        kind = f"list[{f['dtype']}] per robot" if f["per_robot"] else f["dtype"]
        lines.append(f"    - ``{f['name']}`` ({kind}{', after a step' if f['step_only'] else ''}): {f['doc']}")
    return "\n" + "\n".join(lines) + "\n"


if ExploreEnv.__doc__ is not None:  # None under python -OO
    ExploreEnv.__doc__ += _info_doc()
