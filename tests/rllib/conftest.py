"""Fixtures of the Ray RLlib tests (``pip install 'frontier-gym[rllib]'``).

Without Ray these tests are skipped, so the main suite runs without the extra; CI's RLlib stage
sets ``FRONTIER_GYM_REQUIRE_RAY=1``, which turns a missing Ray into a failure instead.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

if os.environ.get("FRONTIER_GYM_REQUIRE_RAY"):
    import ray  # noqa: F401 - an ImportError here fails the stage
else:
    pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """A local Ray of 2 CPUs for the tests of one module (shut down after them)."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()
