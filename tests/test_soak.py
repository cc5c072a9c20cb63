"""A shortened soak: resident memory stays flat over thousands of steps and resets."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from frontier_gym.speed.soak import THRESHOLD


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads VmRSS from /proc")
def test_short_soak_keeps_rss_growth_below_the_threshold(tmp_path: Path) -> None:
    # One world: its episodes do not depend on thread timing, so the run is the same each time.
    # The RSS rises with the first few dozen worlds (new high-water marks of their buffers);
    # a warm-up of 70 % of the calls covers that, the rest would show a leak of a few bytes a step.
    out = tmp_path / "soak.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "soak", "--steps", "16000", "--calls", "30000",
         "--worlds", "1", "--warmup", "0.7", "--json", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads(out.read_text())
    assert result["passed"] is True
    for part, done in (("single", "steps"), ("vector", "calls")):
        r = result[part]
        assert r["episodes"] >= 9, (part, r)  # resets were soaked too (500-step episodes)
        assert r["rss_start_mb"] > 10, (part, r)  # a real RSS reading, not a stub
        assert abs(r["growth"]) < THRESHOLD, (part, r)
        assert r[done] in (16000, 30000), (part, r)
    assert "single env" in proc.stdout and "vector env" in proc.stdout


def test_soak_growth_is_measured_after_the_warm_up(monkeypatch: pytest.MonkeyPatch) -> None:
    """A leak after the warm-up fails the soak; growth during the warm-up does not."""
    from frontier_gym.speed import soak as bench_soak

    def run(rss_of_t: Callable[[int], int]) -> dict[str, Any]:
        t = {"now": 0}
        monkeypatch.setattr(bench_soak, "rss_bytes", lambda: rss_of_t(t["now"]))
        trace = bench_soak._RssTrace(1000, 500)
        for i in range(1000):
            t["now"] = i
            trace.sample(i)
        return trace.result(0)

    mb = 2**20
    warming = run(lambda i: 100 * mb + (min(i, 400) * mb // 10))  # +40 MB, all within the warm-up
    assert warming["passed"] and warming["growth"] == 0.0
    leaking = run(lambda i: 100 * mb + i * mb // 100)  # +1 MB every 100 iterations, throughout
    assert not leaking["passed"] and leaking["growth"] > THRESHOLD
