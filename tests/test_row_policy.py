"""The per-row scoring policy of the ``frontier`` action mode (``frontier_gym.training.row_policy``):
the scores follow the rows wherever a cluster sits, empty rows count for nothing, the value
does not depend on the rows' order, and the policy trains, clones and loads back through
``frontier-gym train``'s path, weights only."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("sb3_contrib")

import frontier_gym  # noqa: E402
from frontier_gym.training.row_policy import FrontierRowExtractor, FrontierRowPolicy, RowScoringHead  # noqa: E402

SMALL = {
    "world": {"width": 10.0, "height": 10.0},
    "episode": {"max_steps": 60},
    "observation": {"crop_size": 16, "global_size": 16, "crop_resolution": 0.6, "max_frontiers": 8,
                    "previous_goal": True},
    "action": {"mode": "frontier"},
}


def policy_on(env) -> FrontierRowPolicy:
    torch.manual_seed(0)
    return FrontierRowPolicy(env.observation_space, env.action_space, lambda _: 1e-3)


def observations(env, n: int = 4, seed: int = 3) -> dict[str, torch.Tensor]:
    """``n`` observations of one episode with at least two valid rows each."""
    obs, _ = env.reset(seed=seed)
    out = []
    rng = np.random.default_rng(seed)
    while len(out) < n:
        mask = env.action_masks()
        if mask.sum() >= 2:
            out.append(obs)
        obs, _, terminated, truncated, _ = env.step(int(rng.choice(np.flatnonzero(mask))))
        assert not (terminated or truncated), "the episode ended before enough tables with two clusters"
    return {k: torch.as_tensor(np.stack([o[k] for o in out])) for k in out[0]}


def scores(policy: FrontierRowPolicy, obs: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
    with torch.no_grad():
        features = policy.extract_features(obs, policy.features_extractor)
        latent_pi, latent_vf = policy.mlp_extractor(features)
        return policy.action_net(latent_pi), policy.value_net(latent_vf)


def test_a_rows_score_follows_its_cluster_to_any_row() -> None:
    env = frontier_gym.make("office", **SMALL)
    policy = policy_on(env)
    obs = observations(env)
    logits, value = scores(policy, obs)
    assert logits.shape == (4, 8) and value.shape == (4, 1)
    valid = obs["frontiers"][..., 0] > 0.5
    for b in range(4):
        assert len(set(logits[b][valid[b]].tolist())) == int(valid[b].sum()), "distinct clusters must get distinct scores"
    # Reverse the order of the rows: every score moves with its row, the value stays.
    order = torch.arange(7, -1, -1)
    moved = {**obs, "frontiers": obs["frontiers"][:, order]}
    logits_moved, value_moved = scores(policy, moved)
    torch.testing.assert_close(logits_moved, logits[:, order])
    torch.testing.assert_close(value_moved, value)


def test_empty_rows_change_nothing_and_are_never_chosen() -> None:
    env = frontier_gym.make("office", **SMALL)
    policy = policy_on(env)
    obs = observations(env)
    logits, value = scores(policy, obs)
    valid = obs["frontiers"][..., 0] > 0.5
    noisy = obs["frontiers"].clone()
    noisy[..., 1:][~valid] = 7.0  # whatever an empty row holds
    logits_noisy, value_noisy = scores(policy, {**obs, "frontiers": noisy})
    torch.testing.assert_close(logits_noisy[valid], logits[valid])
    torch.testing.assert_close(value_noisy, value)
    # Under the mask, the most likely row is a valid one, also when the empty rows score highest.
    favour_empty = (~valid).float() * 100.0

    class FavourEmpty(torch.nn.Module):
        def forward(self, latent: torch.Tensor) -> torch.Tensor:
            return latent + favour_empty

    policy.action_net = FavourEmpty()
    has_empty = (~valid).any(dim=1)
    assert has_empty.any(), "no table with an empty row to test the mask on"
    best = scores(policy, obs)[0].argmax(dim=1)
    assert (~valid[torch.arange(4), best])[has_empty].all(), "the empty rows must score highest before the mask"
    actions, _ = policy.predict({k: v.numpy() for k, v in obs.items()}, deterministic=True, action_masks=valid.numpy())
    assert valid[torch.arange(4), torch.as_tensor(actions)].all(), f"chose an empty row: {actions}"


def test_the_policy_has_no_linear_map_from_features_to_actions() -> None:
    env = frontier_gym.make("office", **SMALL)
    policy = policy_on(env)
    assert isinstance(policy.action_net, torch.nn.Identity)
    assert isinstance(policy.mlp_extractor, RowScoringHead) and isinstance(policy.features_extractor, FrontierRowExtractor)
    # The optimizer holds exactly the policy's parameters (none of a replaced layer).
    held = {id(p) for group in policy.optimizer.param_groups for p in group["params"]}
    assert held == {id(p) for p in policy.parameters()}
    # Its score weights do not grow with the rows of the table: the same weights score every row.
    wide = frontier_gym.make("office", **{**SMALL, "observation": {**SMALL["observation"], "max_frontiers": 32}})
    def score_weights(policy: FrontierRowPolicy) -> int:
        head = policy.mlp_extractor
        return sum(p.numel() for part in (head.score_hidden, head.score_out) for p in part.parameters())

    assert score_weights(policy) == score_weights(policy_on(wide))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"action": {"mode": "velocity"}}, "frontier' action mode"),
        ({"action": {"mode": "discrete"}}, "frontier' action mode"),
        ({"observation_format": "flat"}, "Dict observation with 'frontiers'"),
    ],
)
def test_other_action_modes_are_refused_by_name(overrides: dict, message: str) -> None:
    observation = {k: v for k, v in SMALL["observation"].items() if k != "previous_goal"}
    env = frontier_gym.make("office", **{**SMALL, "observation": observation, **overrides})
    with pytest.raises(ValueError, match=message):
        FrontierRowPolicy(env.observation_space, env.action_space, lambda _: 1e-3)


def test_arguments_it_would_ignore_are_refused_by_name() -> None:
    import gymnasium

    env = frontier_gym.make("office", **SMALL)
    space, actions = env.observation_space, env.action_space
    for kwargs, message in [
        ({"net_arch": [32]}, "net_arch cannot be set"),
        ({"activation_fn": torch.nn.Tanh}, "activation_fn cannot be set"),
        ({"normalize_images": True}, "normalize_images must be False"),
        ({"features_extractor_class": object}, "features extractor is FrontierRowExtractor"),
    ]:
        with pytest.raises(ValueError, match=message):
            FrontierRowPolicy(space, actions, lambda _: 1e-3, **kwargs)
    no_maps = gymnasium.spaces.Dict({k: v for k, v in space.spaces.items() if k != "global_map"})
    with pytest.raises(ValueError, match=r"lacks \['global_map'\]"):
        FrontierRowExtractor(no_maps)
    # The table and the state suffice without the value's maps.
    assert len(FrontierRowExtractor(no_maps, value_maps=False).maps) == 0


def test_ortho_init_false_keeps_pytorchs_initialisation_of_the_scores() -> None:
    """With SB3's ``ortho_init`` (the default) the score layer starts near zero (gain 0.01), so
    every row starts almost equally likely; ``ortho_init=False`` leaves PyTorch's own
    initialisation, as it does in SB3's policies."""
    env = frontier_gym.make("office", **SMALL)

    def score_norm(**kwargs: Any) -> float:
        torch.manual_seed(0)
        policy = FrontierRowPolicy(env.observation_space, env.action_space, lambda _: 1e-3, **kwargs)
        return float(policy.mlp_extractor.score_out.weight.norm())

    ortho, default = score_norm(), score_norm(ortho_init=False)
    assert ortho < 0.05 and default > 10 * ortho, f"score weights' norm: {ortho:.4f} orthogonal, {default:.4f} without"


def test_train_refuses_the_row_policy_outside_maskable_ppo(tmp_path: Path) -> None:
    from frontier_gym.training.train import train

    with pytest.raises(ValueError, match="FrontierRowPolicy scores frontier rows for MaskablePPO"):
        train("office", timesteps=32, envs=1, out=str(tmp_path / "r"), progress=False, algo="ppo",
              policy="FrontierRowPolicy", **SMALL)
    with pytest.raises(ValueError, match="policy must be one of MultiInputPolicy, FrontierRowPolicy"):
        train("office", timesteps=32, envs=1, out=str(tmp_path / "r"), progress=False, policy="RowPolicy", **SMALL)


def test_a_cloned_row_policy_takes_the_nearest_row_and_loads_back_weights_only(tmp_path: Path) -> None:
    """The nearest frontier is "take the cluster of the shortest path", one rule for every row:
    what a per-row score expresses directly. The weights-only load acts as SB3's own file."""
    from sb3_contrib import MaskablePPO

    from frontier_gym.training.train import load_model, model_policy, train

    out = tmp_path / "run"
    path = train(
        scenario="office", timesteps=64, envs=2, out=str(out), seed=0, progress=False, policy="FrontierRowPolicy",
        ppo_kwargs={"n_steps": 32, "batch_size": 64, "learning_rate": 1e-5},
        pretrain={"expert": "nearest", "episodes": 3, "epochs": 60}, **SMALL,
    )
    meta = json.loads((out / "train.json").read_text())
    assert meta["policy"] == "FrontierRowPolicy"
    assert meta["policy_kwargs"] == {}
    agreement = meta["pretrain"]["fit"][-1]["agreement"]
    assert agreement >= 0.9, f"the clone took the nearest frontier's row in only {agreement:.0%} of its states"
    # SB3's own file of the trained model (its loader unpickles: this test's own file).
    trained = MaskablePPO.load(str(out / "model.zip"), device="cpu")
    (out / "model.zip").unlink()  # nothing is unpickled: the weights and train.json suffice
    model, overrides = load_model(path.with_name("policy.pt"))
    assert isinstance(model.policy, FrontierRowPolicy) and overrides == SMALL
    saved, rebuilt = trained.policy.state_dict(), model.policy.state_dict()
    assert saved.keys() == rebuilt.keys() and all(torch.equal(saved[k], rebuilt[k]) for k in saved)
    # The rebuilt model acts as the trained one, step for step, on a fresh episode.
    env = frontier_gym.make("office", **SMALL)
    obs, _ = env.reset(seed=5)
    act, act_trained = model_policy(model, env), model_policy(trained, env)
    for step in range(30):
        a = act(obs)
        assert a == act_trained(obs), f"step {step}: the weights-only model and SB3's file disagree"
        obs, *_ = env.step(a)


def test_a_trusted_checkpoint_of_the_row_policy_loads_as_maskable_ppo(tmp_path: Path) -> None:
    """Checkpoints are SB3 files without a train.json naming them: --trust-model loads them,
    and a row policy is MaskablePPO's although its module is not sb3-contrib's."""
    from frontier_gym.training.train import load_model, train

    out = tmp_path / "run"
    train("office", timesteps=64, envs=1, out=str(out), progress=False, policy="FrontierRowPolicy", checkpoint_every=32,
          ppo_kwargs={"n_steps": 32, "batch_size": 32}, **SMALL)
    checkpoint = sorted((out / "checkpoints").glob("*_steps.zip"))[0]
    model, _ = load_model(checkpoint, trust=True)
    assert type(model).__name__ == "MaskablePPO" and isinstance(model.policy, FrontierRowPolicy)


def test_a_train_json_naming_an_unknown_policy_is_refused(tmp_path: Path) -> None:
    from frontier_gym.training.train import load_model, train

    out = tmp_path / "run"
    train("office", timesteps=32, envs=1, out=str(out), progress=False, policy="FrontierRowPolicy",
          ppo_kwargs={"n_steps": 32, "batch_size": 32}, **SMALL)
    meta = json.loads((out / "train.json").read_text())
    for policy, algo, message in [("builtins.eval", "maskable_ppo", "is not one of MultiInputPolicy"),
                                  ("FrontierRowPolicy", "ppo", "MaskablePPO's, not ppo's")]:
        (out / "train.json").write_text(json.dumps({**meta, "policy": policy, "algo": algo}))
        with pytest.raises(ValueError, match=message):
            load_model(out / "policy.pt")


def test_the_cli_trains_it_and_refuses_it_with_rllib(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from frontier_gym.cli import main

    out = tmp_path / "cli"
    code = main(["train", "--scenario", "office", "--timesteps", "32", "--envs", "1", "--action-mode", "frontier",
                 "--policy", "frontier-rows", "--out", str(out), "--eval-seeds", "1", "--eval-steps", "5", "--quiet"])
    assert code == 0 and json.loads((out / "train.json").read_text())["policy"] == "FrontierRowPolicy"
    capsys.readouterr()
    assert main(["train", "--policy", "frontier-rows", "--engine", "rllib", "--out", str(tmp_path / "r")]) == 2
    assert "--policy frontier-rows is a stable-baselines3 policy: not with --engine rllib" in capsys.readouterr().err
