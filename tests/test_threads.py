"""One object used from two threads at once: the second caller gets a ``StateError`` saying the
object is in use by another thread, never pyo3's bare ``RuntimeError: Already borrowed`` (or a
``PanicException`` from pickling mid-step), and the episode of the thread that kept the object
is what a single thread would have played. Each case in its own interpreter (``run_case``)."""

from __future__ import annotations

import pytest

from test_hardening import run_case

#: A thread calls `advance` (a step of the object under test) until `stop` is set; the main
#: thread meanwhile calls `probe`; both record what their calls raised. `result`: the exception
#: types and messages seen, how often a call met the object in use, and whether the episode
#: equals a fresh one-thread replay of the actions whose steps were taken.
HARNESS = """
import copy, pickle, threading, time
errors, stop, done = [], threading.Event(), []

met = []  # the calls, from either thread, that met the object in use

def attempt(call):
    try:
        call()
    except Exception as e:
        errors.append((type(e).__name__, str(e)))
        if "in use by another thread" in str(e):
            met.append(1)

def worker():
    while not stop.is_set():
        attempt(advance)
        done.append(1)

t = threading.Thread(target=worker)
t.start()
deadline = time.monotonic() + 20
while time.monotonic() < deadline and (len(met) < 20 or len(done) < 5):
    attempt(probe)
stop.set()
t.join()
result = {"types": sorted({k for k, _ in errors}), "in_use": len(met),
          "messages": sorted({m for _, m in errors}), "same": same()}
"""


def _check(outcome: dict, cls: str) -> None:
    assert outcome["type"] is None, outcome
    r = outcome["result"]
    assert r["types"] == ["StateError"], f"a call from a second thread raised {r['types']}, not only StateError"
    assert r["in_use"] >= 20, "the threads never met the object in use; the test did not test"
    assert len(r["messages"]) == 1, f"more than one error: {r['messages']}"
    message = r["messages"][0]
    assert f"this {cls} is in use by another thread" in message, message
    assert "one thread at a time" in message and len(message) < 400, message
    assert r["same"], "the stepping thread's episode differs from the same actions played in one thread"


SIM_SETUP = """
sim = _core.Simulator("office", {"episode": {"max_steps": 100000, "explored_threshold": 0, "end_without_frontiers": False}})
sim.reset(seed=3)
actions = []
def advance():
    a = np.array([[0.6, 0.3 * np.sin(len(actions) / 7.0)]])
    sim.step(a)  # a StateError here would end the thread: no other thread steps it
    actions.append(a)
def same():
    ref = _core.Simulator("office", {"episode": {"max_steps": 100000, "explored_threshold": 0, "end_without_frontiers": False}})
    ref.reset(seed=3)
    for a in actions:
        ref.step(a)
    return bool((ref.poses() == sim.poses()).all() and ref.map_entropy() == sim.map_entropy())
"""


@pytest.mark.parametrize(
    "probe",
    [
        "sim.info()",
        "sim.poses()",
        "sim.frontier_cells()",
        "sim.render(max_side=64)",
        "sim.layout()",
        "sim.observe()",
        "pickle.dumps(sim)",
        "copy.deepcopy(sim)",
        "_core.TeamPolicy().act(sim)",
        "_core.NearestFrontierPolicy().act(sim)",
    ],
)
def test_a_simulator_stepping_in_another_thread_is_in_use(probe: str) -> None:
    outcome = run_case(SIM_SETUP + f"def probe():\n    {probe}\n" + HARNESS, timeout=120)
    _check(outcome, "Simulator")


def test_a_second_thread_stepping_the_same_simulator_is_refused_and_loses_nothing() -> None:
    # The probing thread steps too: its steps that were refused are not in the episode, the
    # ones that were taken are (its actions are logged in the order the steps ran).
    code = SIM_SETUP + """
def probe():
    a = np.array([[0.2, -0.5]])
    sim.step(a)
    actions.append(a)
""" + HARNESS
    _check(run_case(code, timeout=120), "Simulator")


def test_an_env_stepping_in_another_thread_is_in_use() -> None:
    code = """
env = fg.make("office", render_mode="rgb_array", episode={"max_steps": 100000, "explored_threshold": 0, "end_without_frontiers": False})
env.reset(seed=5)
actions = []
def advance():
    a = np.array([0.5, 0.2], dtype=np.float32)
    env.step(a)
    actions.append(a)
def probe():
    env.render()
def same():
    ref = fg.make("office", episode={"max_steps": 100000, "explored_threshold": 0, "end_without_frontiers": False})
    ref.reset(seed=5)
    for a in actions:
        ref.step(a)
    return bool((ref.unwrapped.sim.poses() == env.unwrapped.sim.poses()).all())
""" + HARNESS
    _check(run_case(code, timeout=120), "Simulator")


@pytest.mark.parametrize("probe", ["vec.action_masks()", "vec.layout()", "pickle.dumps(vec)", "vec.render(0)"])
def test_a_vector_simulator_stepping_in_another_thread_is_in_use(probe: str) -> None:
    code = f"""
vec = _core.VectorSimulator("office", 2, 1, {{"episode": {{"max_steps": 100000, "explored_threshold": 0, "end_without_frontiers": False}}}})
vec.reset(np.array([1, 2], dtype=np.uint64))
actions = []
def advance():
    a = np.full((2, 2), 0.4)
    vec.step(a)
    actions.append(a)
def probe():
    {probe}
def same():
    ref = _core.VectorSimulator("office", 2, 1, {{"episode": {{"max_steps": 100000, "explored_threshold": 0, "end_without_frontiers": False}}}})
    ref.reset(np.array([1, 2], dtype=np.uint64))
    for a in actions:
        ref.step(a)
    return bool((ref.buffers()["state"] == vec.buffers()["state"]).all())
""" + HARNESS
    _check(run_case(code, timeout=120), "VectorSimulator")
