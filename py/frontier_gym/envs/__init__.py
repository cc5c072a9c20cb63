"""The environments: :mod:`~frontier_gym.envs.explore` (the single-robot Gymnasium ``Env``),
:mod:`~frontier_gym.envs.vector` (the native vector env), :mod:`~frontier_gym.envs.parallel`
(several robots, a PettingZoo ``ParallelEnv``), and PettingZoo-style entry points of the
multi-robot scenarios, one module per scenario, as PettingZoo's own environment families are
laid out::

    from frontier_gym.envs import hotel_v0, warehouse_v0

    env = hotel_v0.parallel_env()        # ParallelEnv, 2 robots
    aec = warehouse_v0.env()             # AEC form, 4 robots

Each scenario module has ``parallel_env(**kwargs)``, ``env(**kwargs)`` and ``raw_env`` (the
``ParallelEnv`` class); keywords are those of
:class:`frontier_gym.envs.parallel.ExploreParallelEnv` except ``config``, which the module fixes.
"""

__all__ = ["explore", "hotel_v0", "parallel", "vector", "warehouse_v0"]
