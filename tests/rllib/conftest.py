"""Fixtures of the Ray RLlib tests (``pip install 'frontier-gym[rllib]'``).

Without Ray every module here skips itself (``pytest.importorskip``), so the main suite runs
without the extra. CI's RLlib stage sets ``FRONTIER_GYM_REQUIRE_RAY=1``: there a skipped test,
or none run, fails the session.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

_outcomes: dict[str, int] = {"passed": 0, "skipped": 0}


def _ours(nodeid: str) -> bool:
    return "rllib" in nodeid.split("::")[0].split("/")


def pytest_collectreport(report: pytest.CollectReport) -> None:
    if _ours(report.nodeid) and report.skipped:  # a module skipped whole (importorskip)
        _outcomes["skipped"] += 1


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if _ours(report.nodeid) and report.when in ("setup", "call"):
        if report.skipped:
            _outcomes["skipped"] += 1
        elif report.when == "call" and report.passed:
            _outcomes["passed"] += 1


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if os.environ.get("FRONTIER_GYM_REQUIRE_RAY") and (_outcomes["skipped"] or not _outcomes["passed"]):
        print(f"\nFRONTIER_GYM_REQUIRE_RAY: {_outcomes['skipped']} RLlib test(s) skipped, {_outcomes['passed']} passed: a failure here")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """A local Ray of 2 CPUs for the tests of one module (shut down after them)."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()
