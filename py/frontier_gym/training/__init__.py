"""Training with stable-baselines3: :func:`~frontier_gym.training.train.train` (``frontier-gym
train``), behaviour cloning and DAgger (:mod:`~frontier_gym.training.imitation`), and the policy
parts made for this observation (:mod:`~frontier_gym.training.extractor`,
:mod:`~frontier_gym.training.row_policy`). Needs the ``sb3`` extra."""

from frontier_gym.core.extras import missing_extra

try:
    import stable_baselines3  # noqa: F401
    import torch  # noqa: F401
except ImportError as e:  # one line naming the extra, before any submodule fails deeper down
    raise missing_extra("frontier_gym.training (stable-baselines3 training)", e) from e
