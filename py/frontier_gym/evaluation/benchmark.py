"""The benchmark protocol: fixed tracks, splits, budgets and metrics for comparing explorers.

Run as ``frontier-gym benchmark``. A *track* is a scenario (or the generated map dataset) with a
robot count, a step budget and the steps at which the explored fraction is reported. Its test
episodes are fixed:

- **Procedural tracks** (``office``, ``cave``, ``open_field``, ``hotel``): the test worlds are the
  episode seeds ``TEST_SEED_BASE + k`` for ``k < episodes``, with ``TEST_SEED_BASE = 2**63``.
  Training never draws these: ``frontier-gym train`` seeds its worlds below ``2**32 + 1024`` and
  every later reset of a vector env draws its seed from ``[0, 2**63)``. So the train split is
  every seed below ``2**63``, the test split every seed from ``2**63`` on, disjoint by
  construction and the same whatever was trained.
- **Dataset tracks** (``buildings``, ``generalisation``): the maps ``frontier-gym maps`` writes
  for the track's :class:`MapSet` (generated into the benchmark's folder when not given), split
  by a hash of each file name (``world.split``), so a map keeps its split when maps are added;
  the test episodes are the test-split maps drawn by the same test seeds. ``buildings`` is the
  test split (fraction 0.2) of ``--count 50 --seed 0``, every style; ``generalisation`` is 20
  maps of :data:`HELD_OUT_STYLE` (``--count 20 --seed 1 --styles cave``, all of them test): how
  an explorer does on a kind of map its training never met, when its training leaves that style
  out (``datasets.without_styles``).

Every agent runs every test episode of a track with the track's budget (``episode.max_steps``)
and ``episode.explored_threshold = 1.0``, so an episode ends by its budget or when no frontier is
left. Per episode: why it ended (``end_reason``: ``"no_frontier_left"``, ``"explored_threshold"``
or ``"budget"``), explored fraction at each reporting step, steps to 90 / 95 / 99 %, path
length, collisions and, for teams, the overlap of the robots' scans. Per agent: mean ± standard
error over the episodes (steps to X %: over the episodes that reached X %, with their count)
and the episodes that ended for each reason (``ended_<reason>``).
Written into ``--out``: ``episodes.csv`` (one row per episode), ``summary.csv``,
``benchmark.json`` (protocol, episodes with their coverage curves, summary, and every agent
that is not a baseline paired against each baseline on the same episodes), ``results.md`` (the
tables) and ``coverage_<track>.png``.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from frontier_gym.core.notices import progress_bar, pyplot
from frontier_gym.core.spec import shown
from frontier_gym.datasets import STYLES, generate_maps
from frontier_gym.evaluation.evaluate import ENDED_COLUMNS, agent_label, load_agent_models, run_episode

TEST_SEED_BASE = 2**63
"""First episode seed of the test split of every track (the train split is ``[0, 2**63)``)."""

PROTOCOL_VERSION = 1
"""Bumped whenever a track's definition changes, so results of different protocols are not mixed."""

DEFAULT_EPISODES = 20
"""Test episodes per track (the issue of comparing explorers with fewer is their spread)."""

DATASET_COUNT, DATASET_SEED, DATASET_TEST_FRACTION = 50, 0, 0.2
"""The generated buildings of the ``buildings`` track: ``frontier-gym maps --count 50 --seed 0``."""

HELD_OUT_STYLE = "cave"
"""The map style of the ``generalisation`` track: the style a learned model's training leaves out
to be judged there (``examples/train_gain_model.py --hold-out-style``)."""

BASELINES = ("nearest", "utility:n=1", "utility:n=2", "utility:n=3", "exponential", "random")
"""The heuristic explorers every track is run with by default."""

THRESHOLDS = (0.90, 0.95, 0.99)
"""Explored fractions whose first step is reported."""


@dataclass(frozen=True)
class MapSet:
    """The generated maps of a dataset track: ``frontier-gym maps --count COUNT --seed SEED
    --styles … --test-fraction F``."""

    count: int
    seed: int
    styles: tuple[str, ...]
    test_fraction: float
    folder: str
    """The folder name in the benchmark's ``--out`` the maps are generated into."""

    def matches(self, manifest: dict[str, Any]) -> bool:
        """Whether ``manifest`` (a ``manifest.json``) is this set's, complete."""
        return (manifest.get("seed") == self.seed and len(manifest.get("maps", [])) == self.count
                and tuple(manifest.get("styles", STYLES)) == self.styles
                and manifest.get("test_fraction") == self.test_fraction)


@dataclass(frozen=True)
class Track:
    """One benchmark track: where, with how many robots, for how long, reported when."""

    name: str
    scenario: str
    robots: int
    budget: int
    report_at: tuple[int, ...]
    description: str
    overrides: dict[str, Any] = field(default_factory=dict)
    maps: MapSet | None = None
    """A dataset track's maps; None for a procedural track (episodes seed the world)."""

    @property
    def dataset(self) -> bool:
        """Whether the track plays generated map files."""
        return self.maps is not None

    def report_steps(self, budget: int) -> tuple[int, ...]:
        """The reporting steps under ``budget``, then ``budget`` itself."""
        return tuple(b for b in self.report_at if b < budget) + (budget,)

    def episode_overrides(self, budget: int) -> dict[str, Any]:
        """The scenario overrides of a test episode: the budget, no early end but "no frontier left"."""
        episode = {**self.overrides.get("episode", {}), "max_steps": budget, "explored_threshold": 1.0}
        return {**self.overrides, "episode": episode}


TRACKS: dict[str, Track] = {
    t.name: t
    for t in (
        Track("office", "office", 1, 2000, (250, 500, 1000, 2000), "20 × 20 m office, rooms along corridors, 1 robot"),
        Track("cave", "cave", 1, 2000, (250, 500, 1000, 2000), "30 × 30 m cellular-automaton cave, 1 robot"),
        Track("open_field", "open_field", 1, 2000, (250, 500, 1000, 2000), "40 × 40 m field with scattered obstacles, 1 robot"),
        Track("hotel", "hotel", 2, 3000, (500, 1000, 2000, 3000), "Visser & Slamet's hotel arena, 2 robots from the lobby"),
        Track(
            "buildings", "office", 1, 2000, (250, 500, 1000, 2000),
            "test split of 50 generated buildings (6 styles, ROS maps at 0.025–0.1 m), 1 robot",
            maps=MapSet(DATASET_COUNT, DATASET_SEED, STYLES, DATASET_TEST_FRACTION, "maps"),
        ),
        Track(
            "generalisation", "office", 1, 2000, (250, 500, 1000, 2000),
            f"20 generated maps of the {HELD_OUT_STYLE} style, the style training leaves out "
            "(ROS maps at 0.025–0.1 m), 1 robot",
            maps=MapSet(20, 1, (HELD_OUT_STYLE,), 1.0, f"maps-{HELD_OUT_STYLE}"),
        ),
    )
}
"""The tracks of the protocol, by name."""


def seeds_of_test_split(episodes: int) -> list[int]:
    """The episode seeds of a track's test split: ``TEST_SEED_BASE + k``."""
    return [TEST_SEED_BASE + k for k in range(episodes)]


def is_test_seed(seed: int) -> bool:
    """Whether an episode seed belongs to the test split (``seed >= 2**63``)."""
    return seed >= TEST_SEED_BASE


def dataset_folder(out: Path, maps: str | Path | None, progress: bool, track: Track | None = None) -> Path:
    """The map folder of a dataset ``track`` (default ``buildings``): ``maps`` if given, else
    generated into ``out`` (once: an existing, complete folder is reused)."""
    if maps is not None:
        return Path(maps)
    spec = (track or TRACKS["buildings"]).maps
    assert spec is not None, "a dataset track has its maps"
    folder = out / spec.folder
    manifest = folder / "manifest.json"
    if manifest.is_file() and spec.matches(json.loads(manifest.read_text())):
        return folder
    generate_maps(folder, count=spec.count, seed=spec.seed, test_fraction=spec.test_fraction, progress=progress,
                  styles=spec.styles)
    return folder


def first_step(coverage: list[float], threshold: float) -> int | None:
    """The first step whose explored fraction reaches ``threshold``, or None."""
    return next((t for t, c in enumerate(coverage) if c >= threshold), None)


def explored_at(coverage: list[float], step: int) -> float:
    """The explored fraction at ``step``; an episode that ended earlier keeps its last value."""
    return coverage[min(step, len(coverage) - 1)]


def episode_metrics(run: dict[str, Any], track: Track, report_at: tuple[int, ...]) -> dict[str, Any]:
    """The protocol's metrics of one episode from :func:`frontier_gym.evaluation.evaluate.run_episode`'s result."""
    coverage = run["coverage"]
    row: dict[str, Any] = {"track": track.name, "agent": run["agent"], "seed": run["seed"], "steps": run["steps"],
                           "end_reason": run["end_reason"]}
    if track.dataset:
        row["map"] = run["map"]  # the map file the episode seed drew
    row.update({f"explored_at_{s}": explored_at(coverage, s) for s in report_at})
    row.update({f"steps_to_{round(100 * x)}": first_step(coverage, x) for x in THRESHOLDS})
    row["path_length_m"] = run["path_length_m"]
    row["collisions"] = run["collisions"]
    if track.robots > 1:
        row["overlap_fraction"] = run["overlap_fraction"]
    row["given_up_goals"] = run["given_up_goals"]
    return row


def mean_se(values: list[float]) -> tuple[float, float]:
    """Mean and standard error of the mean (0 for one value); NaN, NaN for none."""
    if not values:
        return math.nan, math.nan
    mean = statistics.fmean(values)
    se = statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else 0.0
    return mean, se


def summarize(rows: list[dict[str, Any]], report_at: tuple[int, ...], robots: int) -> list[dict[str, Any]]:
    """Per agent (in first-seen order): mean and standard error of every metric, and how many
    episodes ended for each reason (``ended_<reason>``)."""
    out = []
    for agent in dict.fromkeys(r["agent"] for r in rows):
        rs = [r for r in rows if r["agent"] == agent]
        s: dict[str, Any] = {"track": rs[0]["track"], "agent": agent, "episodes": len(rs)}
        keys = [f"explored_at_{b}" for b in report_at] + ["path_length_m", "collisions"]
        if robots > 1:
            keys.append("overlap_fraction")
        for k in keys:
            s[f"{k}_mean"], s[f"{k}_se"] = mean_se([float(r[k]) for r in rs])
        for x in THRESHOLDS:
            k = f"steps_to_{round(100 * x)}"
            reached = [float(r[k]) for r in rs if r[k] is not None]
            s[f"{k}_mean"], s[f"{k}_se"] = mean_se(reached)
            s[f"{k}_reached"] = len(reached)
        for reason in ENDED_COLUMNS:
            s[f"ended_{reason}"] = sum(r["end_reason"] == reason for r in rs)
        out.append(s)
    return out


def paired(rows: list[dict[str, Any]], report_at: tuple[int, ...]) -> list[dict[str, Any]]:
    """Every agent that is not one of :data:`BASELINES` (a model, a teacher, the learned gain)
    against every baseline of the run, on the episodes both played (the same test seeds):
    mean and standard error of its explored fraction minus the baseline's at each report step
    (``diff_at_<step>_mean`` / ``_se``)."""
    by_agent: dict[str, dict[Any, dict[str, Any]]] = {}
    for r in rows:
        by_agent.setdefault(r["agent"], {})[r["seed"]] = r
    baselines = [a for a in by_agent if a in BASELINES]
    out = []
    for agent, episodes in by_agent.items():
        if agent in BASELINES:
            continue
        for baseline in baselines:
            seeds = [seed for seed in episodes if seed in by_agent[baseline]]
            row: dict[str, Any] = {"agent": agent, "against": baseline, "episodes": len(seeds)}
            for b in report_at:
                key = f"explored_at_{b}"
                diffs = [float(episodes[seed][key]) - float(by_agent[baseline][seed][key]) for seed in seeds]
                row[f"diff_at_{b}_mean"], row[f"diff_at_{b}_se"] = mean_se(diffs)
            out.append(row)
    return out


def paired_table(pairs: list[dict[str, Any]], report_at: tuple[int, ...], labels: dict[str, str]) -> str:
    """:func:`paired` as a Markdown table (signed mean ± standard error)."""
    head = ["agent", "minus"] + [f"@ {b}" for b in report_at]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for p in pairs:
        cells = [labels.get(p["agent"], p["agent"]), labels.get(p["against"], p["against"])]
        cells += [f"{p[f'diff_at_{b}_mean']:+.3f} ± {p[f'diff_at_{b}_se']:.3f}" for b in report_at]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _fmt(mean: float, se: float, digits: int) -> str:
    if math.isnan(mean):
        return "-"
    return f"{mean:.{digits}f} ± {se:.{digits}f}"


def markdown_table(summary: list[dict[str, Any]], track: Track, report_at: tuple[int, ...], labels: dict[str, str]) -> str:
    """One track's summary as a Markdown table (mean ± standard error; the last column counts
    the episodes that ended with no frontier left / at the explored threshold / at the budget)."""
    head = ["agent"] + [f"explored @ {b}" for b in report_at]
    head += [f"steps to {round(100 * x)} %" for x in THRESHOLDS] + ["path (m)", "collisions"]
    if track.robots > 1:
        head.append("overlap")
    head.append("ended " + "/".join(ENDED_COLUMNS.values()))
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for s in summary:
        n = s["episodes"]
        cells = [labels.get(s["agent"], s["agent"])]
        cells += [_fmt(s[f"explored_at_{b}_mean"], s[f"explored_at_{b}_se"], 3) for b in report_at]
        for x in THRESHOLDS:
            k = f"steps_to_{round(100 * x)}"
            cells.append(f"{_fmt(s[k + '_mean'], s[k + '_se'], 0)} ({s[k + '_reached']}/{n})")
        cells.append(_fmt(s["path_length_m_mean"], s["path_length_m_se"], 1))
        cells.append(_fmt(s["collisions_mean"], s["collisions_se"], 1))
        if track.robots > 1:
            cells.append(_fmt(s["overlap_fraction_mean"], s["overlap_fraction_se"], 3))
        cells.append("/".join(str(s[f"ended_{reason}"]) for reason in ENDED_COLUMNS))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _plot(rows: list[dict[str, Any]], runs: list[dict[str, Any]], track: Track, budget: int, path: Path, labels: dict[str, str]) -> bool:
    plt = pyplot(path.name)
    if plt is None:
        return False
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for agent in dict.fromkeys(r["agent"] for r in rows):
        curves = [r["coverage"] for r in runs if r["agent"] == agent]
        # An episode that ended early (no frontier left) keeps its last value to the budget.
        padded = np.array([c + [c[-1]] * (budget + 1 - len(c)) for c in curves])
        mean = padded.mean(axis=0)
        se = padded.std(axis=0, ddof=1) / math.sqrt(len(curves)) if len(curves) > 1 else np.zeros_like(mean)
        x = np.arange(budget + 1)
        ax.plot(x, mean, label=labels.get(agent, agent))
        ax.fill_between(x, mean - se, mean + se, alpha=0.25)
    ax.set_xlabel("step")
    ax.set_ylabel("explored fraction")
    ax.set_title(f"{track.name}: mean ± standard error over {len(runs) // max(1, len(set(r['agent'] for r in rows)))} test episodes")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def _run_one(job: tuple[str, int, str, int, int, dict[str, Any]]) -> dict[str, Any]:
    """One episode in a worker process (each loads its models itself: they do not pickle)."""
    scenario, robots, agent, seed, budget, overrides = job
    return run_episode(scenario, robots, agent, seed, budget, **overrides)


def run_track(
    track: Track,
    agents: list[str],
    episodes: int,
    budget: int,
    out: Path,
    maps: str | Path | None = None,
    jobs: int = 1,
    progress: bool = True,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """Every agent on every test episode of ``track``: (episode rows, summary rows, raw runs)."""
    overrides = track.episode_overrides(budget)
    if track.maps is not None:
        # --maps names the buildings track's folder; every other dataset track generates its own.
        folder = dataset_folder(out, maps if track.name == "buildings" else None, progress, track)
        overrides = {**overrides, "world": {"generator": "dataset", "map_dir": str(folder.resolve()), "split": "test",
                                             "test_fraction": track.maps.test_fraction}}
    models = load_agent_models(agents)  # refuses a bad spec before anything runs
    work = [(track.scenario, track.robots, a, s, budget, overrides) for a in agents for s in seeds_of_test_split(episodes)]
    runs = []
    with progress_bar(len(work), unit="episode", desc=f"benchmark {track.name}", enabled=progress) as bar:
        if jobs > 1:
            import multiprocessing

            with multiprocessing.get_context("spawn").Pool(jobs) as pool:
                for run in pool.imap(_run_one, work):
                    runs.append(run)
                    bar.update(1)
        else:
            for scenario, robots, agent, seed, steps, extra in work:
                runs.append(run_episode(scenario, robots, agent, seed, steps, loaded_model=models.get(agent), **extra))
                bar.update(1)
    report_at = track.report_steps(budget)
    rows = [episode_metrics(r, track, report_at) for r in runs]
    return rows, summarize(rows, report_at, track.robots), runs


def benchmark(
    tracks: list[str] | None = None,
    agents: list[str] | None = None,
    episodes: int = DEFAULT_EPISODES,
    budget: int | None = None,
    out: str | Path = "benchmark",
    maps: str | Path | None = None,
    jobs: int = 1,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the protocol on ``tracks`` (default: all) with ``agents`` (default: :data:`BASELINES`),
    print each track's table and write the results into ``out``; returns what ``benchmark.json``
    holds.

    ``agents`` are specs of :func:`frontier_gym.evaluation.evaluate.parse_agent`; a model is
    ``model:NAME`` (a shipped model, :mod:`frontier_gym.models`) or ``model:PATH``. ``budget``
    replaces every track's step budget and ``episodes`` the number of test episodes: results
    with either changed are marked ``"protocol": false`` (quick checks, not the protocol)."""
    names = list(tracks or TRACKS)
    unknown = [t for t in names if t not in TRACKS]
    if unknown:
        raise ValueError(f"unknown track {shown(unknown[0])}: allowed are {', '.join(TRACKS)}")
    if int(episodes) < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    if budget is not None and int(budget) < 1:
        raise ValueError(f"budget must be at least 1 step, got {budget}")
    agents = list(agents or BASELINES)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    labels = {a: agent_label(a) for a in agents}
    standard = episodes == DEFAULT_EPISODES and budget is None
    result: dict[str, Any] = {"protocol_version": PROTOCOL_VERSION, "protocol": standard, "tracks": {}}
    all_rows, all_summary, tables = [], [], []
    for name in names:
        track = TRACKS[name]
        b = track.budget if budget is None else int(budget)
        rows, summary, runs = run_track(track, agents, episodes, b, out_dir, maps=maps, jobs=jobs, progress=progress)
        report_at = track.report_steps(b)
        table = markdown_table(summary, track, report_at, labels)
        pairs = paired(rows, report_at)
        if pairs:
            table += ("\n\nPaired on the same test episodes (explored fraction, agent minus baseline, mean ± "
                      "standard error):\n\n" + paired_table(pairs, report_at, labels))
        heading = f"### {track.name}: {track.description}; {episodes} test episodes, {b}-step budget (mean ± standard error)"
        print(f"\n{heading}\n\n{table}")
        tables.append(f"{heading}\n\n{table}\n")
        _plot(rows, runs, track, b, out_dir / f"coverage_{track.name}.png", labels)
        result["tracks"][name] = {
            **{k: v for k, v in asdict(track).items() if k != "report_at"},
            "dataset": track.dataset,
            "budget": b,
            "report_at": list(report_at),
            "test_seeds": [TEST_SEED_BASE, TEST_SEED_BASE + episodes - 1],
            "summary": summary,
            "paired": pairs,
            "episodes": [{**row, "coverage": run["coverage"]} for row, run in zip(rows, runs)],
        }
        all_rows += rows
        all_summary += summary
    _write_csv(out_dir / "episodes.csv", all_rows)
    _write_csv(out_dir / "summary.csv", all_summary)
    (out_dir / "benchmark.json").write_text(json.dumps(result, indent=1))
    (out_dir / "results.md").write_text("\n".join(tables))
    return result


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        for r in rows:
            w.writerow(r)
