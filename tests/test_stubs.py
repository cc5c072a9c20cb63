"""py/frontier_gym/_core.pyi declares exactly what frontier_gym._core exports."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest

import frontier_gym
from frontier_gym import _core

STUB = Path(frontier_gym.__file__).with_name("_core.pyi")


def _tree() -> ast.Module:
    return ast.parse(STUB.read_text(), filename=str(STUB))


def _top_level_names(tree: ast.Module) -> dict[str, ast.AST]:
    out: dict[str, ast.AST] = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = node
    return out


def _class(tree: ast.Module, name: str) -> ast.ClassDef:
    node = _top_level_names(tree)[name]
    assert isinstance(node, ast.ClassDef)
    return node


def _members(cls: ast.ClassDef) -> dict[str, ast.FunctionDef]:
    return {n.name: n for n in cls.body if isinstance(n, ast.FunctionDef)}


def _is_property(fn: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)


def test_stub_exists_and_is_shipped_with_py_typed() -> None:
    assert STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def test_every_public_name_is_declared_and_vice_versa() -> None:
    declared = {n for n in _top_level_names(_tree()) if not n.startswith("_")}
    public = {n for n in dir(_core) if not n.startswith("_")}
    assert declared == public


def test_version_and_all_are_declared() -> None:
    names = _top_level_names(_tree())
    assert "__version__" in names and isinstance(_core.__version__, str)
    assert _core.__version__ == frontier_gym.__version__
    stub_all = ast.literal_eval(names["__all__"].value)
    assert stub_all == list(_core.__all__)
    assert set(stub_all) <= set(names)


def test_exception_bases_match() -> None:
    tree = _tree()
    for name, base in [("ConfigError", ValueError), ("MapFileError", ValueError),
                       ("ActionError", ValueError), ("StateError", RuntimeError)]:
        cls = _class(tree, name)
        assert [b.id for b in cls.bases if isinstance(b, ast.Name)] == [base.__name__]
        assert issubclass(getattr(_core, name), base)


@pytest.mark.parametrize("cls_name", ["Simulator", "NearestFrontierPolicy"])
def test_class_members_match(cls_name: str) -> None:
    cls = _class(_tree(), cls_name)
    members = _members(cls)
    runtime = getattr(_core, cls_name)
    public_runtime = {n for n in dir(runtime) if not n.startswith("_")}
    declared = {n for n in members if not n.startswith("_")}
    assert declared == public_runtime
    assert "__new__" in members  # pyo3 classes are constructed by __new__
    for name, fn in members.items():
        if name.startswith("__"):
            continue
        attr = inspect.getattr_static(runtime, name)
        if _is_property(fn):
            assert inspect.isdatadescriptor(attr), f"{cls_name}.{name} is not a property at runtime"
        else:
            assert callable(attr) and not inspect.isdatadescriptor(attr), f"{cls_name}.{name} is not a method"


@pytest.mark.parametrize("cls_name", ["Simulator", "NearestFrontierPolicy"])
def test_method_parameters_match_text_signatures(cls_name: str) -> None:
    """Parameter names and defaults in the stub equal the compiled `__text_signature__`."""
    runtime = getattr(_core, cls_name)
    for name, fn in _members(_class(_tree(), cls_name)).items():
        if _is_property(fn):
            continue
        target = runtime if name == "__new__" else getattr(runtime, name)
        sig = inspect.signature(target)
        stub_params = [a.arg for a in fn.args.args]
        assert stub_params[0] == ("cls" if name == "__new__" else "self")
        rt_params = [p for p in sig.parameters if p not in ("self", "cls")]
        assert stub_params[1:] == rt_params, f"{cls_name}.{name}"
        stub_defaults = [ast.literal_eval(d) for d in fn.args.defaults]
        rt_defaults = [p.default for p in sig.parameters.values() if p.default is not inspect.Parameter.empty]
        assert stub_defaults == rt_defaults, f"{cls_name}.{name}"


def test_function_parameters_match() -> None:
    names = _top_level_names(_tree())
    for name in ["builtin_scenarios", "scenario_text", "validate_config", "save_png"]:
        fn = names[name]
        assert isinstance(fn, ast.FunctionDef)
        sig = inspect.signature(getattr(_core, name))
        assert [a.arg for a in fn.args.args] == list(sig.parameters), name
        rt_defaults = [p.default for p in sig.parameters.values() if p.default is not inspect.Parameter.empty]
        assert [ast.literal_eval(d) for d in fn.args.defaults] == rt_defaults, name


def test_numpy_return_dtypes_are_declared() -> None:
    """The dtypes in the stub's annotations are those the methods return."""
    members = _members(_class(_tree(), "Simulator"))
    env = frontier_gym.make("cave")
    env.reset(seed=0)
    sim = env.sim
    for name, dtype in [("belief_logodds", "int16"), ("belief_probability", "float32"),
                        ("cell_states", "uint8"), ("ground_truth", "bool_"), ("explorable", "bool_"),
                        ("frontier_cells", "int64"), ("reference_frontier_cells", "int64"),
                        ("poses", "float64"), ("render", "uint8")]:
        annotation = ast.unparse(members[name].returns)
        assert annotation == f"npt.NDArray[np.{dtype}]", (name, annotation)
        assert getattr(sim, name)().dtype == getattr(__import__("numpy"), dtype), name


def test_info_keys_match_the_step_info_typed_dict() -> None:
    """The keys of ``Simulator.info()`` and of a step's info are those ``_StepInfo`` declares
    (``NotRequired`` ones only where they apply)."""
    fields = {
        n.target.id: ast.unparse(n.annotation).startswith("NotRequired")
        for n in _class(_tree(), "_StepInfo").body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
    }
    required = {k for k, optional in fields.items() if not optional}
    sim = _core.Simulator("office")
    sim.reset(0)
    after_reset = set(sim.info())
    *_, info = sim.step(np.zeros((1, 2)))
    for keys in (after_reset, set(info)):
        assert required <= keys <= set(fields), keys ^ set(fields)
    assert "overlap_area" in required and "overlap_fraction" in required


@pytest.mark.slow
def test_mypy_stubtest_if_available(tmp_path: Path) -> None:
    """mypy's stubtest compares the stub against the runtime module (skipped without mypy;
    ~25 s, most of it type-checking numpy's stubs)."""
    import os
    import subprocess
    import sys

    pytest.importorskip("mypy.stubtest")
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "frontier_gym._core"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
        env={**os.environ, "MYPY_CACHE_DIR": str(tmp_path / "mypy_cache")},
    )
    assert r.returncode == 0, r.stdout + r.stderr
