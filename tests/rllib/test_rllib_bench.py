"""``frontier-gym bench rllib``: every figure of the README's table, from one small run."""

from __future__ import annotations

import pytest

pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")

import json
from pathlib import Path

from frontier_gym import cli


def test_bench_rllib_measures_both_vectorizations_and_ppo(tmp_path: Path, capsys):
    out = tmp_path / "bench.json"
    code = cli.main(["bench", "rllib", "--env-runners", "1", "--worlds", "2", "--steps", "32", "--repeats", "1",
                     "--iterations", "1", "--json", str(out)])
    assert code == 0, capsys.readouterr().err
    (row,) = json.loads(out.read_text())
    assert row["env_runners"] == 1 and row["worlds_per_runner"] == 2
    for key in ("sample_native", "sample_sync", "ppo_native", "env_step_ms_native", "env_step_ms_sync", "module_ms_native"):
        assert row[key] > 0, key
    assert abs(row["speedup"] - row["sample_native"] / row["sample_sync"]) < 1e-9
    assert "native batch" in capsys.readouterr().out
