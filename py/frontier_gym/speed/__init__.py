"""Speed and memory benchmarks behind ``frontier-gym bench``: the step
(:mod:`~frontier_gym.speed.step`), the detectors (:mod:`~frontier_gym.speed.detectors`), the
vector env and PPO (:mod:`~frontier_gym.speed.vector`), RLlib sampling
(:mod:`~frontier_gym.speed.rllib`) and memory over long runs (:mod:`~frontier_gym.speed.soak`)."""
