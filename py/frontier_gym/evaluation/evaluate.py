"""Evaluation of baselines (and trained models) on the same worlds, seeds and metrics.

Run as ``frontier-gym eval``. Every agent runs every seed of the scenario; per run it records
the explored fraction after every step, why the episode ended (``end_reason``:
``"no_frontier_left"``, ``"explored_threshold"`` or ``"budget"``), the steps to 90 % and 95 %, the path length, the
collisions, the goals the baseline gave up (``given_up_goals``), the overlap between the robots' scans, the explored area per region (worlds with
region labels: rooms, corridors, lobby) and the room share, and the decision and detector time
per step. Results: a table (mean ± std over seeds), per-run CSV and JSON, a PNG of the coverage
curves with their spread over seeds, and optionally a GIF of each agent's first episode.
"""

from __future__ import annotations

import csv
import json
import math
import re
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

import frontier_gym
from frontier_gym import models
from frontier_gym._core import scenario_robots
from frontier_gym.agents import FrontierTeam, LookaheadTeacher
from frontier_gym.core.notices import aligned, progress_bar, pyplot
from frontier_gym.core.spec import merged, shown, with_robots
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.models.files import load_model, model_policy, random_policy, team_model_policy

ROOM_SHARE_STEP = 300
"""The step at which the room share and the explored area per region are also recorded (the
balance of gain against distance shows early, before everything is explored)."""

REGION_NAMES = {1: "lobby", 2: "corridor", 3: "room"}
"""Names of the region labels of ``Simulator.region_labels()`` (0 is wall)."""

GIF_FRAMES = 300
"""Most frames of an episode GIF when ``gif_every`` is left to its default."""


def _team_states(sim: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(known, free)`` masks of what the team knows: the team map's, or with a map per robot
    (``map.sharing``) cells known, resp. free, in any robot's map."""
    robots = 1 if sim.map_sharing == "team" else sim.num_robots
    states = [sim.cell_states(r) for r in range(robots)]
    known = np.logical_or.reduce([s != 0 for s in states])
    free = np.logical_or.reduce([s == 1 for s in states])
    return known, free


def _room_share(env: Any) -> float | None:
    """Share of the known free area lying in rooms (worlds with region labels, e.g. the hotel);
    the rest is corridors and lobby."""
    labels = env.sim.region_labels()
    if labels is None:
        return None
    known_free = _team_states(env.sim)[1]
    free_area = np.count_nonzero(known_free & (labels > 0))
    return float(np.count_nonzero(known_free & (labels == 3)) / free_area) if free_area else 0.0


def region_name(label: int) -> str:
    """``"room"``, ``"corridor"``, ``"lobby"``, or ``"label_<n>"`` for a label without a name."""
    return REGION_NAMES.get(int(label), f"label_{int(label)}")


def region_areas(
    labels: np.ndarray, states: np.ndarray, explorable: np.ndarray, cell_area: float
) -> dict[str, float]:
    """Explored area per region label, m²: known cells of the explorable area (what
    ``explored_fraction`` counts) carrying each label other than 0. Every label found on an
    explorable cell gets an entry, so the areas sum to the explored area when every explorable
    cell is labelled, and to less otherwise."""
    explored = (states != 0) & explorable
    return {
        region_name(v): float(np.count_nonzero(explored & (labels == v)) * cell_area)
        for v in np.unique(labels[explorable])
        if v != 0
    }


def _regions(env: Any) -> dict[str, float | None]:
    """The room share, the explored area and the explored area per region, m² (region keys only
    on worlds with region labels)."""
    sim = env.sim
    known, explorable = _team_states(sim)[0], sim.explorable()
    # The known cells as states region_areas reads (0 unknown, else known).
    states = known.astype(np.uint8)
    cell_area = sim.resolution**2
    out: dict[str, float | None] = {
        "room_share": _room_share(env),
        "explored_m2": float(np.count_nonzero(known & explorable) * cell_area),
    }
    labels = sim.region_labels()
    if labels is not None:
        for name, area in region_areas(labels, states, explorable, cell_area).items():
            out[f"explored_{name}_m2"] = area
    return out


def _gif_name(agent: str, taken: set[str]) -> str:
    """A file name for the GIF of ``agent``, unique among ``taken``."""
    stem = re.sub(r"[^A-Za-z0-9._=-]+", "_", agent).strip("_.") or "agent"
    name, k = stem, 1
    while name in taken:
        k += 1
        name = f"{stem}_{k}"
    taken.add(name)
    return f"{name}.gif"


def _require_pillow() -> Any:
    try:
        from PIL import Image
    except ImportError as e:
        raise RuntimeError("writing GIFs needs Pillow, a dependency of frontier-gym: pip install pillow") from e
    return Image


def _write_gif(path: Path, frames: list[Any]) -> None:
    """Frames (palette images) as an endlessly looping GIF at 20 frames per second."""
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=50, loop=0, optimize=False)


#: The parameters each baseline reads (``seed``: the random choice's; ``hysteresis``: the
#: utility-based choices'; ``on_arrival=1``: re-assign on arrival instead of every step).
AGENT_PARAMETERS: dict[str, tuple[str, ...]] = {
    "utility": ("n", "hysteresis", "on_arrival"),
    "exponential": ("lam", "hysteresis", "on_arrival"),
    "nearest": ("on_arrival",),
    "random": ("seed", "on_arrival"),
    # Privileged: utility A/d^n with the area a visit would truly reveal as A (a teacher).
    "oracle": ("n", "hysteresis", "on_arrival"),
    # Privileged: utility A/d^n whose decisions are checked by rollouts in the true world.
    # learned_gain=1: its candidates ranked with the learned gain (the learned lookahead's teacher).
    "lookahead": ("n", "candidates", "horizon", "learned_gain"),
    # Uniform random actions of the action space (valid rows in the frontier mode), one
    # robot: the floor a trained policy must beat.
    "random_actions": ("seed",),
    # Utility A/d^n whose A(f) is a shipped learned gain (frontier_gym.training.gain); gain=NAME
    # names which (frontier_gym.models.gains(); default the one trained on office and buildings).
    "utility_learned": ("n", "gain"),
    # The lookahead teacher's student: its decisions taken by a network reading the belief
    # (frontier_gym.training.lookahead); margin in percentage points.
    "learned_lookahead": ("n", "candidates", "margin"),
}


#: The on/off parameters: what 1 and what 0 mean.
SWITCHES = {
    "on_arrival": ("re-assign on arrival", "every step"),
    "learned_gain": ("candidates ranked with the learned gain", "with A(f)"),
}


def parse_agent(spec: str) -> tuple[str, dict[str, float]]:
    """``"utility:n=2"`` → ``("utility", {"n": 2.0})``; ``"model:path.zip"`` → a model file;
    ``"model:NAME"`` → the ``policy.pt`` of a shipped model (:mod:`frontier_gym.models`)."""
    name, _, rest = spec.partition(":")
    if name == "model":
        if not rest:
            raise ValueError("model agents need a file or a shipped model's name: model:PATH.zip, model:NAME")
        return name, {"path": models.resolve(rest)}  # type: ignore[dict-item]
    if name not in AGENT_PARAMETERS:
        raise ValueError(f"unknown agent {shown(name)}; allowed: utility[:n=N], exponential[:lam=L], nearest, random, oracle[:n=N], "
                         "lookahead[:n=N,candidates=K,horizon=H,learned_gain=1], random_actions, utility_learned[:n=N,gain=NAME], "
                         "learned_lookahead[:n=N,candidates=K,margin=M], model:PATH")
    allowed = AGENT_PARAMETERS[name]
    params: dict[str, float] = {}
    for part in filter(None, rest.split(",")):
        key, _, value = part.partition("=")
        if key not in allowed:
            raise ValueError(f"unknown parameter {shown(key[:40])} of agent {shown(name)}; allowed: {', '.join(allowed)}")
        if key in params:
            raise ValueError(f"parameter {key} of agent {shown(name)} is given twice")
        if key == "gain":  # a shipped learned gain, by its folder's name
            if value not in models.gains():
                raise ValueError(f"parameter gain of agent {shown(name)} names a shipped learned gain: one of "
                                 f"{', '.join(models.gains()) or 'none'}, got {shown(value[:40])}")
            params[key] = value  # type: ignore[assignment]
            continue
        if key == "seed":  # an integer as written: a float would round it above 2**53
            # ASCII digits only: str.isdigit also takes "²", which int() refuses.
            if not (value.isascii() and value.isdigit()) or len(value) > 20 or int(value) >= 2**64:
                raise ValueError(f"parameter seed of agent {shown(name)} must be an integer in [0, 2^64), got {shown(value[:40])}")
            params[key] = int(value)
            continue
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not math.isfinite(number):
            raise ValueError(f"parameter {key} of agent {shown(name)} must be a finite number, got {shown(value[:40])}")
        if key in ("candidates", "horizon") and not (number.is_integer() and 1 <= number <= 10_000):
            raise ValueError(f"parameter {key} of agent {shown(name)} must be an integer in [1, 10000], got {shown(value[:40])}")
        if key in SWITCHES and number not in (0.0, 1.0):
            on, off = SWITCHES[key]
            raise ValueError(f"parameter {key} of agent {shown(name)} is 1 ({on}) or 0 ({off}), got {shown(value[:40])}")
        params[key] = number
    return name, params


def agent_label(spec: str) -> str:
    """A readable name of an agent spec, for plots: ``"utility:n=2"`` → ``"utility, n = 2"``,
    ``"nearest"`` → ``"nearest frontier"``, ``"model:runs/ppo/model.zip"`` → ``"model ppo/model.zip"``."""
    name, params = parse_agent(spec)
    if name == "model" and spec.partition(":")[2] in models.available():
        return f"{spec.partition(':')[2]} (shipped)"
    if name == "model":
        path = Path(str(params["path"]))
        return f"model {Path(path.parent.name) / path.name}" if path.parent.name else f"model {path.name}"
    base = {"utility": "utility A/d^n", "exponential": "exponential", "nearest": "nearest frontier", "random": "random frontier",
            "oracle": "oracle (true gain) A/d^n", "lookahead": "lookahead teacher A/d^n",
            "random_actions": "random actions", "utility_learned": "utility A/d^n, learned gain",
            "learned_lookahead": "learned lookahead A/d^n"}[name]
    fmt = lambda v: f"{v:g}"  # noqa: E731
    parts = []
    if name in ("utility", "oracle"):
        parts.append(f"n = {fmt(params.get('n', 1.0))}")
    if name == "utility_learned":
        parts.append(f"n = {fmt(params.get('n', 2.0))}")
        if "gain" in params:
            parts.append(f"gain {params['gain']}")
    if name in ("lookahead", "learned_lookahead"):
        parts.append(f"n = {fmt(params.get('n', 2.0))}")
        parts.extend(f"{key} {fmt(params[key])}" for key in ("candidates", "horizon", "margin") if key in params)
        if params.get("learned_gain"):
            parts.append("learned gain")
    if name == "exponential":
        parts.append(f"λ = {fmt(params.get('lam', 0.5))}")
    if params.get("hysteresis"):
        parts.append(f"hysteresis {fmt(params['hysteresis'])}")
    if params.get("on_arrival"):
        parts.append("reassigned on arrival")
    if "seed" in params:
        parts.append(f"seed {fmt(params['seed'])}")
    return ", ".join([base, *parts])


def baseline_agent(env: Any, name: str, params: dict[str, float], seed: int = 0) -> Any:
    """The :class:`~frontier_gym.agents.FrontierTeam` of a parsed baseline spec (see
    :func:`parse_agent`) on ``env``; ``seed`` seeds the random choice unless the spec does.
    ``lookahead`` is the :class:`~frontier_gym.agents.LookaheadTeacher` (one robot),
    ``utility_learned`` the :class:`~frontier_gym.training.gain.LearnedGainUtility`,
    ``learned_lookahead`` the :class:`~frontier_gym.training.lookahead.LearnedLookahead` (one robot)."""
    if name in ("lookahead", "learned_lookahead") and not isinstance(getattr(env, "unwrapped", None), ExploreEnv):
        who = "the lookahead teacher" if name == "lookahead" else "the learned lookahead"
        raise ValueError(f"{who} drives one robot: --robots 1")
    if name == "learned_lookahead":
        from frontier_gym.training.lookahead import LearnedLookahead

        return LearnedLookahead(env, n=params.get("n", 2.0), candidates=int(params.get("candidates", 4)),
                                margin=params.get("margin", 0.0))
    if name == "lookahead":
        gains = None
        if params.get("learned_gain"):
            from frontier_gym.training.gain import load
            from frontier_gym.training.lookahead import learned_gains

            gains = learned_gains(load())
        return LookaheadTeacher(env, n=params.get("n", 2.0), candidates=int(params.get("candidates", 4)),
                                horizon=int(params.get("horizon", 200)), gains=gains)
    if name == "utility_learned":
        # Without the sb3 extra, importing frontier_gym.training is one MissingExtraError line.
        from frontier_gym.training.gain import LearnedGainUtility

        if "gain" in params:
            return LearnedGainUtility(env, n=params.get("n", 2.0), folder=models.gain_folder(str(params["gain"])))
        return LearnedGainUtility(env, n=params.get("n", 2.0))
    return FrontierTeam(
        env,
        choice="utility" if name == "oracle" else name,
        gain="revealed" if name == "oracle" else "estimate",
        n=params.get("n", 1.0),
        lam=params.get("lam", 0.5),
        seed=int(params.get("seed", seed)),
        reassign="on_arrival" if params.get("on_arrival", 0.0) else "every_step",
        hysteresis=params.get("hysteresis", 0.0),
    )


def run_episode(
    scenario: str,
    robots: int,
    agent: str,
    seed: int,
    steps: int,
    gif: str | Path | None = None,
    gif_every: int = 0,
    trust_model: bool = False,
    loaded_model: tuple[Any, dict[str, Any]] | None = None,
    **overrides: Any,
) -> dict[str, Any]:
    """One episode of ``agent`` (a spec, see :func:`parse_agent`); returns its metrics.

    A ``model:PATH`` agent is loaded by :func:`frontier_gym.models.files.load_model` (``trust_model``:
    whether a file not written by ``frontier-gym train`` may be unpickled) unless
    ``loaded_model`` (what ``load_model`` returned) is given.

    With ``gif`` (a file path), also writes the episode as an animated GIF of the env's
    ``rgb_array`` render: the first frame after reset, then every ``gif_every``-th step (0: as
    many steps as keep the GIF within ``GIF_FRAMES`` frames of the step budget) and the last.
    """
    name, params = parse_agent(agent)
    if name == "model":
        # The environment the model was trained in (train.json), then the given overrides.
        model, trained_with = loaded_model or load_model(str(params["path"]), trust=trust_model)
        overrides = merged(trained_with, overrides)
    episode = {**overrides.pop("episode", {}), "max_steps": steps}
    image: Any = _require_pillow() if gif is not None else None
    render_mode = "rgb_array" if gif is not None else None
    # Reset, every `every`-th step and the last step: at most GIF_FRAMES frames by default.
    every = gif_every if gif_every > 0 else max(1, math.ceil(steps / (GIF_FRAMES - 1)))
    # A multi-agent model (RLlib, shared policy) drives every robot of the team.
    team_model = name == "model" and getattr(model, "multi_agent", False)
    # One robot plays the single-robot env (no PettingZoo needed); a team the parallel env.
    single = not team_model and (name == "model" or robots == 1)
    if name == "random_actions" and not single:
        raise ValueError("random_actions drives one robot: --robots 1")
    if single:
        overrides = with_robots(scenario, robots, overrides) if name != "model" else overrides
        env: Any = frontier_gym.make(scenario, render_mode=render_mode, info_timings=True, episode=episode, **overrides)
        if name == "model" and getattr(model, "observation_wrapper", None) is not None:
            env = model.observation_wrapper(env)  # e.g. the learned-gain column the model reads
        obs, info = env.reset(seed=seed)
        if name == "model":
            decide = model_policy(model, env)
        elif name == "random_actions":
            decide = random_policy(env, int(params.get("seed", seed)))
        else:
            policy = baseline_agent(env, name, params, seed)

            def decide(o: Any) -> Any:
                return policy.act(o)

    elif team_model:
        env = frontier_gym.parallel_env(scenario, robots=robots, render_mode=render_mode, episode=episode, **overrides)
        obs, infos = env.reset(seed=seed)
        info = infos["robot_0"]

        decide = team_model_policy(model, env)

    else:
        env = frontier_gym.parallel_env(scenario, robots=robots, render_mode=render_mode, episode=episode, **overrides)
        policy = baseline_agent(env, name, params, seed)
        obs, infos = env.reset(seed=seed)
        info = infos["robot_0"]

        def decide(o: Any) -> Any:
            return policy.act(o)

    frames: list[Any] = []

    def capture() -> None:
        # Palette images: a few hundred frames stay small in memory and in the file.
        frames.append(image.fromarray(env.render()).quantize(colors=64))

    if gif is not None:
        capture()
    coverage = [info["explored_fraction"]]
    decision, detector = [], []
    total = 0.0
    done = False
    while not done:
        start = time.perf_counter()
        action = decide(obs)
        decision.append(time.perf_counter() - start)
        if single:
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            detector.append(info["timings"]["frontier"])
        else:
            obs, _, terms, truncs, infos = env.step(action)
            info = infos["robot_0"]
            terminated, truncated = any(terms.values()), any(truncs.values())
            detector.append(env.sim.timings()["frontier"])
        coverage.append(info["explored_fraction"])
        done = terminated or truncated
        if gif is not None and (done or (len(coverage) - 1) % every == 0):
            capture()
        if len(coverage) - 1 == ROOM_SHARE_STEP:
            early = _regions(env)
    final = _regions(env)
    if len(coverage) - 1 < ROOM_SHARE_STEP:
        early = final
    if gif is not None:
        _write_gif(Path(gif), frames)

    def first(threshold: float) -> int | None:
        return next((t for t, c in enumerate(coverage) if c >= threshold), None)

    return {
        "agent": agent,
        "seed": seed,
        "steps": len(coverage) - 1,
        # Why it ended: "no_frontier_left", "explored_threshold" or "budget" (frontier_gym.END_REASONS).
        "end_reason": frontier_gym.END_REASONS[int(info["end_reason"])],
        "explored_fraction": coverage[-1],
        # The sum of the rewards (one robot; None for a team).
        "return": total if single else None,
        "steps_to_90": first(0.9),
        "steps_to_95": first(0.95),
        "path_length_m": info["path_length"],
        "collisions": info["total_collisions"],
        "given_up_goals": None if name in ("model", "random_actions") else policy.given_up(),
        "overlap_m2": info["overlap_area"],
        "overlap_fraction": info["overlap_fraction"],
        **final,
        **{f"{k}_at_{ROOM_SHARE_STEP}": v for k, v in early.items()},
        "decision_ms": 1e3 * statistics.median(decision) if decision else 0.0,
        "detector_ms": 1e3 * statistics.median(detector) if detector else 0.0,
        # The map file a dataset or file world played (its name), None for a generated world.
        "map": Path(env.sim.map_file).name if env.sim.map_file is not None else None,
        # Maps of the dataset folder skipped because they did not load (world.skip_bad_maps).
        "skipped_maps": [Path(p).name for p, _ in env.sim.skipped_maps()],
        "coverage": coverage,
    }


def load_agent_models(agents: list[str], trust_model: bool = False) -> dict[str, tuple[Any, dict[str, Any]]]:
    """Every spec of ``agents`` checked (a bad one raises before anything runs), and each model
    agent loaded once: spec → what :func:`frontier_gym.models.files.load_model` returns, for
    :func:`run_episode`'s ``loaded_model``."""
    models: dict[str, tuple[Any, dict[str, Any]]] = {}
    for a in agents:
        name, params = parse_agent(a)
        if name == "model" and a not in models:
            models[a] = load_model(str(params["path"]), trust=trust_model)
    return models


def evaluate(
    scenario: str,
    agents: list[str],
    seeds: list[int],
    steps: int,
    robots: int | None = None,
    out: str | None = None,
    progress: bool = True,
    gif: str | None = None,
    gif_every: int = 0,
    trust_model: bool = False,
    **overrides: Any,
) -> list[dict[str, Any]]:
    """Every agent on every seed; prints the table, writes CSV/JSON/PNG into ``out``.

    Model agents (``model:PATH``) are loaded once, before anything runs; ``trust_model``: see
    :func:`frontier_gym.models.files.load_model`.

    With ``gif`` (a folder), each agent's episode on the first seed is also written there as
    ``<agent>.gif`` (see :func:`run_episode` for ``gif_every``); each run records its GIF's path
    under ``"gif"`` (None for the other seeds). ``robots``: the team size (default: the
    scenario's own robot count, with its configured spawn poses).
    """
    if robots is None:
        robots = scenario_robots(scenario)
    models = load_agent_models(agents, trust_model)
    if gif_every < 0:
        raise ValueError(f"gif_every must be at least 0 (0: automatic), got {gif_every}")
    if gif is not None:
        _require_pillow()
    taken: set[str] = set()
    gifs = {a: Path(gif) / _gif_name(a, taken) for a in agents} if gif is not None else {}
    runs = []
    with progress_bar(len(agents) * len(seeds), unit="run", desc="eval", enabled=progress) as bar:
        for agent in agents:
            for k, seed in enumerate(seeds):
                path = gifs[agent] if gif is not None and k == 0 else None
                run = run_episode(
                    scenario, robots, agent, seed, steps, gif=path, gif_every=gif_every,
                    loaded_model=models.get(agent), **dict(overrides),
                )
                if gif is not None:
                    run["gif"] = None if path is None else str(path)
                runs.append(run)
                bar.update(1)
    _print_table(runs, scenario, robots, steps)
    skipped = skipped_map_names(runs)
    if skipped:
        print(f"skipped {len(skipped)} map(s) that did not load: {', '.join(skipped)}")
    if out:
        out_dir = Path(out)
        out_dir.mkdir(parents=True, exist_ok=True)
        # Every key of every run (region keys exist only on labelled worlds), in first-seen order.
        fields = [k for k in dict.fromkeys(k for r in runs for k in r) if k != "coverage"]
        with (out_dir / "runs.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields, restval="")
            w.writeheader()
            for r in runs:
                w.writerow({k: ";".join(r[k]) if isinstance(r[k], list) else r[k] for k in fields if k in r})
        (out_dir / "runs.json").write_text(json.dumps(runs, indent=2))
        _plot(runs, out_dir / "coverage.png", scenario)
    return runs


def skipped_map_names(runs: list[dict[str, Any]]) -> list[str]:
    """The dataset maps any of ``runs`` skipped (``world.skip_bad_maps``), each once, sorted."""
    return sorted({name for r in runs for name in r.get("skipped_maps", [])})


def _mean_std(values: list[float]) -> str:
    if not values:
        return "-"
    m = statistics.fmean(values)
    s = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{m:.3g} ± {s:.2g}"


ENDED_COLUMNS = {"no_frontier_left": "frontier", "explored_threshold": "threshold", "budget": "budget"}
"""The end reasons of an episode (``frontier_gym.END_REASONS`` but ``"running"``), with their
short names in the tables."""


def end_reason_counts(runs: list[dict[str, Any]]) -> str:
    """How many of ``runs`` ended for each reason of :data:`ENDED_COLUMNS`: ``"3/0/2"``."""
    return "/".join(str(sum(r["end_reason"] == name for r in runs)) for name in ENDED_COLUMNS)


def _print_table(runs: list[dict[str, Any]], scenario: str, robots: int, steps: int) -> None:
    print(f"{scenario}, {robots} robot(s), {steps}-step budget; mean ± std over seeds")
    cols = ["explored", "to 90 %", "to 95 %", "path m", "collisions", "given up", "overlap %", f"rooms@{ROOM_SHARE_STEP}", "decide ms", "detect ms",
            "ended " + "/".join(ENDED_COLUMNS.values())]
    by_agent: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        by_agent.setdefault(r["agent"], []).append(r)
    table = []
    for agent, rs in by_agent.items():
        reached = lambda k: [float(r[k]) for r in rs if r[k] is not None]  # noqa: E731
        table.append([
            agent,
            _mean_std([r["explored_fraction"] for r in rs]),
            _mean_std(reached("steps_to_90")) + f" ({len(reached('steps_to_90'))}/{len(rs)})",
            _mean_std(reached("steps_to_95")) + f" ({len(reached('steps_to_95'))}/{len(rs)})",
            _mean_std([r["path_length_m"] for r in rs]),
            _mean_std([float(r["collisions"]) for r in rs]),
            _mean_std([float(r["given_up_goals"]) for r in rs if r.get("given_up_goals") is not None]),
            _mean_std([100.0 * r["overlap_fraction"] for r in rs]),
            _mean_std([r[f"room_share_at_{ROOM_SHARE_STEP}"] for r in rs if r["room_share"] is not None]),
            _mean_std([r["decision_ms"] for r in rs]),
            _mean_std([r["detector_ms"] for r in rs]),
            end_reason_counts(rs),
        ])
    print("\n".join(aligned(["agent", *cols], table)))
    regions = [k[len("explored_") : -len("_m2")] for k in dict.fromkeys(k for r in runs for k in r) if _is_region_key(k)]
    if not regions:
        return
    print(f"explored area per region, m² (at step {ROOM_SHARE_STEP} / at the end)")
    header = ["agent", *(name for g in regions for name in (f"{g}@{ROOM_SHARE_STEP}", g))]
    table = []
    for agent, rs in by_agent.items():
        cells = [agent]
        for g in regions:
            for key in (f"explored_{g}_m2_at_{ROOM_SHARE_STEP}", f"explored_{g}_m2"):
                cells.append(_mean_std([float(r[key]) for r in rs if r.get(key) is not None]))
        table.append(cells)
    print("\n".join(aligned(header, table)))


def _is_region_key(key: str) -> bool:
    """``explored_<region>_m2``, the end-of-episode area of one region."""
    return key.startswith("explored_") and key.endswith("_m2") and key != "explored_m2"


def _plot(runs: list[dict[str, Any]], path: Path, scenario: str) -> None:
    plt = pyplot(path.name)  # the runs are written; only the plot is optional
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for agent in dict.fromkeys(r["agent"] for r in runs):
        curves = [r["coverage"] for r in runs if r["agent"] == agent]
        n = max(len(c) for c in curves)
        padded = np.array([c + [c[-1]] * (n - len(c)) for c in curves])
        mean = padded.mean(axis=0)
        ax.plot(mean, label=agent_label(agent))
        ax.fill_between(np.arange(n), padded.min(axis=0), padded.max(axis=0), alpha=0.2)
    ax.set_xlabel("step")
    ax.set_ylabel("explored fraction")
    ax.set_title(f"Coverage on {scenario} (mean, min–max over seeds)")
    ax.set_ylim(0, 1)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def evaluate_model(
    model_path: str | None, scenario: str, seeds: list[int], steps: int, trust_model: bool = False, **overrides: Any
) -> list[dict[str, Any]]:
    """Explored fraction and return of a saved model (or uniform random actions when
    ``model_path`` is None) on fixed seeds, single env, deterministic actions: the episodes of
    :func:`run_episode` (``model:PATH`` or ``random_actions``). A model is run with the
    overrides it was trained with, then ``overrides``; ``trust_model``: see :func:`load_model`."""
    agent = "random_actions" if model_path is None else f"model:{model_path}"
    loaded = None if model_path is None else load_model(model_path, trust=trust_model)
    runs = [run_episode(scenario, 1, agent, seed, steps, loaded_model=loaded, **dict(overrides)) for seed in seeds]
    return [{"seed": r["seed"], "return": r["return"], "explored_fraction": r["explored_fraction"]} for r in runs]
