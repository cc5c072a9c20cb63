"""A real two-node Ray cluster on this machine: training from the command line with
``--address``, samples from both nodes, the checkpoint restored and evaluated."""

from __future__ import annotations

import pytest

pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from frontier_gym import cli

START_TIMEOUT = 120.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_start(*args: str, log: Path) -> subprocess.Popen:
    """``ray start ... --block`` in its own process group: stopping it stops that node's Ray
    processes (and only those)."""
    return subprocess.Popen(
        [sys.executable, "-m", "ray.scripts.scripts", "start", "--block", "--num-cpus", "1",
         "--disable-usage-stats", *args],
        stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True,
    )


def stop(node: subprocess.Popen) -> None:
    if node.poll() is None:
        os.killpg(node.pid, signal.SIGTERM)
        try:
            node.wait(timeout=10)  # `ray start --block` may not exit on SIGTERM alone
        except subprocess.TimeoutExpired:
            os.killpg(node.pid, signal.SIGKILL)
            node.wait()


@pytest.fixture
def two_node_cluster(tmp_path: Path) -> Iterator[str]:
    """A head and a second node of 1 CPU each on 127.0.0.1; their address. Stopped afterwards,
    also when the test fails."""
    import ray

    port = free_port()
    address = f"127.0.0.1:{port}"
    # Ray's socket paths must stay short: a temp folder of its own under the system's.
    temp_dir = tempfile.mkdtemp(prefix="fgray")
    nodes = [ray_start("--head", "--node-ip-address", "127.0.0.1", "--port", str(port), "--include-dashboard=false",
                       "--temp-dir", temp_dir, log=tmp_path / "head.log")]
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not (Path(temp_dir) / "ray_current_cluster").exists():
            assert nodes[0].poll() is None, (tmp_path / "head.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "the head node did not start"
            time.sleep(0.5)
        nodes.append(ray_start("--address", address, "--node-ip-address", "127.0.0.1", log=tmp_path / "worker.log"))
        ray.init(address=address, log_to_driver=False)
        while len([n for n in ray.nodes() if n["Alive"]]) < 2:
            assert nodes[1].poll() is None, (tmp_path / "worker.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "the second node did not join"
            time.sleep(0.5)
        yield address
    finally:
        ray.shutdown()
        for node in reversed(nodes):
            stop(node)
        shutil.rmtree(temp_dir, ignore_errors=True)


def test_training_on_a_two_node_cluster_samples_on_both_and_its_checkpoint_restores_and_evaluates(
    two_node_cluster: str, tmp_path: Path, capsys
):
    import ray
    import torch
    from ray.rllib.algorithms.algorithm import Algorithm

    from frontier_gym.rllib.train import load_policy

    out = tmp_path / "run"
    code = cli.main([
        "train", "--engine", "rllib", "--address", two_node_cluster, "--env-runners", "2", "--envs-per-runner", "2",
        "--timesteps", "1", "--action-mode", "frontier", "--out", str(out), "--eval-seeds", "1", "--eval-steps", "20",
        "--quiet",
    ])
    assert code == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    assert 0.0 < summary["trained_explored"] <= 1.0

    # One iteration, and its samples came from both nodes of the cluster.
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert len(rows) == 1 and int(rows[0]["env_steps"]) >= 2 * 2 * 64
    nodes = {n["NodeID"][:12] for n in ray.nodes() if n["Alive"]}
    assert len(nodes) == 2 and set(rows[0]["sampling_nodes"].split()) == nodes

    record = json.loads((out / "train.json").read_text())
    assert record["engine"] == "rllib" and record["scenario"] == "office" and record["env_runners"] == 2
    assert record["overrides"] == {"action": {"mode": "frontier"}} and record["policy_file"] == "policy.pt"
    assert (out / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # RLlib's checkpoint restores (env runners again on the cluster) with the trained weights.
    checkpoint = out / "checkpoint"
    saved = torch.load(checkpoint / "policy.pt", weights_only=True)
    restored = Algorithm.from_checkpoint(str(checkpoint))
    try:
        assert restored.config.num_env_runners == 2
        weights = restored.get_module().state_dict()
        assert set(weights) == set(saved) and all(torch.equal(weights[k], saved[k]) for k in saved)
    finally:
        restored.stop()
    policy, overrides = load_policy(checkpoint)
    assert overrides == {"action": {"mode": "frontier"}}
    assert all(torch.equal(policy.module.state_dict()[k], saved[k]) for k in saved)

    # The checkpoint against a baseline on the same seeds.
    eval_dir = tmp_path / "eval"
    code = cli.main(["eval", "--model", str(checkpoint), "--agent", "nearest", "--seeds", "0", "1", "--steps", "20",
                     "--out", str(eval_dir), "--quiet"])
    assert code == 0, capsys.readouterr().err
    runs = json.loads((eval_dir / "runs.json").read_text())
    assert [(r["agent"], r["seed"]) for r in runs] == [
        ("nearest", 0), ("nearest", 1), (f"model:{checkpoint}", 0), (f"model:{checkpoint}", 1)
    ]
    assert all(0.0 < r["explored_fraction"] <= 1.0 and r["steps"] == 20 for r in runs)


def test_an_address_without_a_cluster_fails_at_once(tmp_path: Path, capsys):
    import ray

    assert not ray.is_initialized()  # else train would use that Ray and never look at --address
    port = free_port()  # nobody listens on it
    start = time.monotonic()
    code = cli.main(["train", "--engine", "rllib", "--address", f"127.0.0.1:{port}", "--timesteps", "1",
                     "--out", str(tmp_path / "run"), "--quiet"])
    assert code == 1 and time.monotonic() - start < 30
    err = capsys.readouterr().err
    assert f"no Ray cluster at 127.0.0.1:{port}" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["train", "--engine", "rllib", "--address", "head-node", "--out", str(tmp_path / "run"), "--quiet"]) == 2
    assert "allowed: HOST:PORT" in capsys.readouterr().err
