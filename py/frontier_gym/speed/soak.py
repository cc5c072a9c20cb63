"""Soak test: does memory stay flat over a long run of steps and resets?

Run as ``frontier-gym bench soak`` (or ``python -m frontier_gym.speed.soak``). It steps one
:class:`ExploreEnv` ``steps`` times and one :class:`ExploreVectorEnv` of ``worlds`` worlds
``calls`` times with random actions, in episodes of :data:`EPISODE_STEPS` steps so that worlds
are regenerated often (resets included), and reads the process's resident memory (RSS: ``VmRSS``
of ``/proc/self/status``, or the peak RSS of ``getrusage`` where there is no ``/proc``) after a
few hundred times along each run. The growth is the median RSS of the last quarter of the run
after its warm-up share over the median of the first quarter after it: the RSS rises with the
first worlds, then wanders by about a megabyte as worlds differ (most with the vector env's
threads), while a leak of a few bytes per step climbs steadily over hundreds of thousands of
steps. The run passes when each growth stays below :data:`THRESHOLD`.
"""

from __future__ import annotations

import gc
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

STEPS = 200_000
CALLS = 60_000
WORLDS = 8
#: The vector env's RSS rises in steps as worlds of new sizes come (allocator arenas) and is
#: flat from about 25 000 calls of 8 worlds on: the warm-up covers that, the rest shows a leak.
WARMUP = 0.5
THRESHOLD = 0.01
#: Episode budget of the soak: short episodes, so that resets (new worlds) are soaked too.
EPISODE_STEPS = 500


def rss_bytes() -> int:
    """The resident memory of this process, bytes (the current RSS from ``/proc``, else the
    peak RSS, which also only grows when memory does)."""
    status = Path("/proc/self/status")
    if status.exists():
        for line in status.read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)  # bytes on macOS, KiB elsewhere


class _RssTrace:
    """RSS sampled about 400 times along a run of ``total`` iterations, the first ``warm`` of
    them the warm-up."""

    def __init__(self, total: int, warm: int) -> None:
        self.every, self.warm = max(1, total // 400), warm
        self.samples: list[int] = []
        self.warm_peak = 0
        self.start = time.perf_counter()

    def sample(self, t: int) -> None:
        if t == self.warm:
            self.start = time.perf_counter()  # the timing covers the measured part only
        if t % self.every and t != self.warm:
            return
        rss = rss_bytes()
        if t < self.warm:
            self.warm_peak = max(self.warm_peak, rss)
        else:
            self.samples.append(rss)

    def result(self, episodes: int, **extra: Any) -> dict[str, Any]:
        gc.collect()
        self.samples.append(rss_bytes())
        # Medians of the first and the last quarter of the samples after the warm-up: the RSS
        # wanders by about a megabyte as worlds differ; a leak moves the median, noise does not.
        q = max(1, len(self.samples) // 4)
        start, end = statistics.median(self.samples[:q]), statistics.median(self.samples[-q:])
        growth = (end - start) / start
        return {
            **extra,
            "rss_start_mb": start / 2**20,
            "rss_end_mb": end / 2**20,
            "rss_warmup_peak_mb": self.warm_peak / 2**20,
            "rss_peak_mb": max(self.samples) / 2**20,
            "growth": growth,
            "seconds": time.perf_counter() - self.start,
            "episodes": episodes,
            "passed": growth < THRESHOLD,
        }


def soak_single(config: str, steps: int, warmup: float, seed: int = 0) -> dict[str, Any]:
    """``steps`` steps of one env with random actions, resetting at each episode's end."""
    import frontier_gym

    env = frontier_gym.make(config, episode={"max_steps": EPISODE_STEPS})
    env.action_space.seed(seed)
    env.reset(seed=seed)
    warm = int(steps * warmup)
    trace, episodes = _RssTrace(steps, warm), 0
    for t in range(steps):
        trace.sample(t)
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            episodes += 1
            env.reset(seed=seed + episodes)
    result = trace.result(episodes, steps=steps, warmup_steps=warm)
    env.close()
    return result


def soak_vector(config: str, calls: int, worlds: int, warmup: float, seed: int = 0) -> dict[str, Any]:
    """``calls`` calls of a vector env of ``worlds`` worlds with random actions (autoreset)."""
    import numpy as np

    from frontier_gym.envs.vector import ExploreVectorEnv

    venv = ExploreVectorEnv(worlds, config, episode={"max_steps": EPISODE_STEPS})
    venv.action_space.seed(seed)
    venv.reset(seed=seed)
    warm = int(calls * warmup)
    trace, episodes = _RssTrace(calls, warm), 0
    for t in range(calls):
        trace.sample(t)
        _, _, terminated, truncated, _ = venv.step(venv.action_space.sample())
        episodes += int(np.count_nonzero(terminated | truncated))
    result = trace.result(episodes, calls=calls, worlds=worlds, warmup_calls=warm)
    venv.close()
    return result


def run_soak(
    config: str = "office",
    steps: int = STEPS,
    calls: int = CALLS,
    worlds: int = WORLDS,
    warmup: float = WARMUP,
    json_path: str | None = None,
) -> dict[str, Any]:
    """Both soaks, printed; ``"passed"`` when each RSS growth after warm-up is below
    :data:`THRESHOLD`."""
    single = soak_single(config, steps, warmup)
    vector = soak_vector(config, calls, worlds, warmup)
    result = {
        "config": config,
        "episode_steps": EPISODE_STEPS,
        "threshold": THRESHOLD,
        "single": single,
        "vector": vector,
        "passed": single["passed"] and vector["passed"],
    }
    print(f"soak on {config}, episodes of {EPISODE_STEPS} steps, random actions; warm-up: the first {warmup:.0%} of each run")
    for name, r, what in (
        ("single env", single, f"{steps} steps"),
        ("vector env", vector, f"{calls} calls x {worlds} worlds"),
    ):
        print(
            f"{name}: {what}, {r['episodes']} episodes: RSS {r['rss_start_mb']:.1f} MB after the warm-up, "
            f"{r['rss_end_mb']:.1f} MB at the end ({r['growth']:+.2%}, threshold {THRESHOLD:.0%}; peak "
            f"{r['rss_peak_mb']:.1f} MB; {r['seconds']:.1f} s measured): {'ok' if r['passed'] else 'GROWTH'}"
        )
    if json_path:
        Path(json_path).write_text(json.dumps(result, indent=2) + "\n")
    return result
