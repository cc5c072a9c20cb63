"""Evaluation: episodes of baselines and models on the same worlds and seeds
(:mod:`~frontier_gym.evaluation.evaluate`, ``frontier-gym eval``) and the benchmark protocol
(:mod:`~frontier_gym.evaluation.benchmark`, ``frontier-gym benchmark``)."""
