"""The Python package's modules form no import cycle, counting imports made inside functions.

Imports inside functions hide cycles from Python (both modules load, in whichever order the
first caller happens to pick) but not from a reader, who follows one scenario through the
code into a module and back. The graph here is read from the source, statically, as
``env_core/tests/module_graph.rs`` reads the core's: an edge for every ``import`` of one of the
package's own modules at any depth, to the module and to each subpackage on the way (importing
``frontier_gym.training.extractor`` runs ``frontier_gym/training/__init__.py`` first). A
planted cycle checks that the check can fail.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import pickle
from pathlib import Path

import pytest

import frontier_gym
from frontier_gym._moved import MOVED

PACKAGE_DIR = Path(frontier_gym.__file__).resolve().parent


def module_names(package_dir: Path) -> dict[str, Path]:
    """Dotted name → file of every module of the package at ``package_dir``."""
    root = package_dir.name
    out = {}
    for f in sorted(package_dir.rglob("*.py")):
        parts = [root, *f.relative_to(package_dir).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def import_graph(package_dir: Path, aliases: dict[str, str] | None = None) -> dict[str, set[str]]:
    """Module → the package's modules it imports anywhere in its source (``aliases``: old
    module paths and the module each one is)."""
    modules = module_names(package_dir)
    root = package_dir.name
    aliases = aliases or {}

    def targets(name: str, importer: str) -> set[str]:
        name = aliases.get(name, name)
        if name not in modules:
            return set()
        parts = name.split(".")
        # The module named, and the subpackages an import of it runs on the way, but not the
        # importer's own packages: those run before any of their modules in every case.
        own = {".".join(importer.split(".")[:k]) for k in range(1, len(importer.split(".")))}
        return {name} | {".".join(parts[:k]) for k in range(2, len(parts))} - own

    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        package = name if is_package else name.rpartition(".")[0]
        edges: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name == root or alias.name.startswith(root + "."):
                        edges |= targets(alias.name, name)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                if source != root and not source.startswith(root + "."):
                    continue
                edges |= targets(source, name)
                for alias in node.names:  # `from pkg import submodule`
                    edges |= targets(f"{source}.{alias.name}", name)
        edges.discard(name)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, …, a]``, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)) is not None:
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


def test_the_package_has_no_import_cycle() -> None:
    graph = import_graph(PACKAGE_DIR, MOVED)
    assert len(graph) >= 40, f"the graph found only {len(graph)} modules: is the package where the test looks?"
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_a_planted_cycle_is_found_through_an_import_inside_a_function(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from pkg.sub import b\n    return b\n")
    (pkg / "sub" / "b.py").write_text("from .. import a\n")
    graph = import_graph(pkg)
    assert graph["pkg.a"] == {"pkg.sub", "pkg.sub.b"}
    assert graph["pkg.sub.b"] == {"pkg", "pkg.a"}  # `from .. import a`: the root named, then its module
    assert find_cycle(graph) == ["pkg.a", "pkg.sub.b", "pkg.a"]
    (pkg / "sub" / "b.py").write_text("import os\n")
    assert find_cycle(import_graph(pkg)) is None


def test_a_subpackage_init_that_imports_back_is_a_cycle(tmp_path: Path) -> None:
    # `pkg/sub/__init__.py` importing `pkg.c`, which imports `pkg.sub.d`: running `pkg.sub.d`
    # runs the subpackage first, so this is a cycle although no module imports its importer.
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from pkg import c\n")
    (pkg / "sub" / "d.py").write_text("")
    (pkg / "c.py").write_text("import pkg.sub.d\n")
    assert find_cycle(import_graph(pkg)) is not None


def _needs(module: str) -> str | None:
    """The optional package an old path needs, when it is not installed."""
    for prefix, extra in (("frontier_gym.rllib", "ray"),):
        if module.startswith(prefix) and importlib.util.find_spec(extra) is None:
            return extra
    return None


@pytest.mark.parametrize(("old", "new"), sorted(MOVED.items()))
def test_an_old_module_path_is_the_moved_module(old: str, new: str) -> None:
    if (missing := _needs(new)) is not None:
        pytest.skip(f"{new} needs {missing}")
    moved = importlib.import_module(old)
    assert moved is importlib.import_module(new), f"import {old} gave another module than {new}"
    assert moved.__spec__ is not None and moved.__spec__.name == new, "the moved module lost its own __spec__"


def test_an_old_path_in_a_pickle_finds_the_class() -> None:
    # What a pickle written before the move holds: the class by its first module path.
    assert pickle.loads(b"cfrontier_gym.env\nExploreEnv\n.") is frontier_gym.ExploreEnv
    assert pickle.loads(b"cfrontier_gym.multi\nExploreParallelEnv\n.").__module__ == "frontier_gym.envs.parallel"


def test_the_public_paths_of_the_design_import() -> None:
    from frontier_gym.agents import FrontierTeam, NearestFrontier
    from frontier_gym.envs import hotel_v0, warehouse_v0
    from frontier_gym.errors import ConfigError, UnexpectedArgumentError
    from frontier_gym.vector import ExploreVectorEnv

    assert frontier_gym.ConfigError is ConfigError and issubclass(UnexpectedArgumentError, TypeError)
    assert ExploreVectorEnv.__module__ == "frontier_gym.envs.vector"
    assert callable(hotel_v0.parallel_env) and callable(warehouse_v0.env)
    assert NearestFrontier.__module__ == FrontierTeam.__module__ == "frontier_gym.agents"
