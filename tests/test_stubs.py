"""py/frontier_gym/_core.pyi declares exactly what frontier_gym._core exports: the same names,
kinds, docstrings and (where the compiled object has a ``__text_signature__``) parameters."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import frontier_gym
from frontier_gym import _core

STUB = Path(frontier_gym.__file__).with_name("_core.pyi")

PUBLIC = sorted(n for n in dir(_core) if not n.startswith("_"))
EXCEPTIONS = [n for n in PUBLIC if inspect.isclass(getattr(_core, n)) and issubclass(getattr(_core, n), BaseException)]
CLASSES = [n for n in PUBLIC if inspect.isclass(getattr(_core, n)) and n not in EXCEPTIONS]
FUNCTIONS = [n for n in PUBLIC if inspect.isbuiltin(getattr(_core, n))]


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


def _is_dunder(name: str) -> bool:
    return name.startswith("__") and name.endswith("__")


def _runtime_members(cls: type) -> dict[str, Any]:
    """The public members a compiled class defines itself (as stored: descriptors unresolved):
    its methods and properties, and the protocol methods it implements (``__reduce__``), but
    not the constructor (documented on the class), private helpers (``_from_state``) or
    attributes such as ``__doc__``."""
    return {
        n: v
        for n, v in vars(cls).items()
        if (not n.startswith("_") or (_is_dunder(n) and callable(v))) and n != "__new__"
    }


def _is_staticmethod(fn: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in fn.decorator_list)


def _doc(obj: Any) -> str | None:
    """A compiled object's docstring after ``inspect.cleandoc`` (None when it has none)."""
    doc = obj.__doc__
    return inspect.cleandoc(doc) if doc else None


def _stub_parameters(fn: ast.FunctionDef, skip_first: bool) -> list[tuple[str, str, Any]]:
    """(name, kind, default) of a stub function's parameters, like ``inspect.Parameter``."""
    a = fn.args
    positional = [*a.posonlyargs, *a.args]
    defaults: list[Any] = [inspect.Parameter.empty] * (len(positional) - len(a.defaults))
    defaults += [ast.literal_eval(d) for d in a.defaults]
    out = [(p.arg, "POSITIONAL_ONLY" if p in a.posonlyargs else "POSITIONAL_OR_KEYWORD", d)
           for p, d in zip(positional, defaults)]
    if a.vararg:
        out.append((a.vararg.arg, "VAR_POSITIONAL", inspect.Parameter.empty))
    for p, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((p.arg, "KEYWORD_ONLY", inspect.Parameter.empty if d is None else ast.literal_eval(d)))
    if a.kwarg:
        out.append((a.kwarg.arg, "VAR_KEYWORD", inspect.Parameter.empty))
    return out[1:] if skip_first else out


def _runtime_parameters(obj: Any, method: bool = False) -> list[tuple[str, str, Any]]:
    """(name, kind, default) from the compiled ``__text_signature__``; for a method, without
    its ``$self``."""
    params = list(inspect.signature(obj).parameters.values())
    if method:
        assert params and params[0].name == "self", params
        params = params[1:]
    return [(p.name, p.kind.name, p.default) for p in params]


def test_stub_exists_and_is_shipped_with_py_typed() -> None:
    assert STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def test_every_public_name_is_declared_and_vice_versa() -> None:
    declared = {n for n in _top_level_names(_tree()) if not n.startswith("_")}
    assert declared == set(PUBLIC)
    # The kinds below partition the module: nothing public escapes the checks that follow.
    assert sorted([*EXCEPTIONS, *CLASSES, *FUNCTIONS]) == PUBLIC
    assert len(CLASSES) == 4 and len(EXCEPTIONS) == 5, (CLASSES, EXCEPTIONS)


def test_version_and_all_are_declared() -> None:
    names = _top_level_names(_tree())
    assert "__version__" in names and isinstance(_core.__version__, str)
    assert _core.__version__ == frontier_gym.__version__
    stub_all = ast.literal_eval(names["__all__"].value)
    assert stub_all == list(_core.__all__)
    assert set(stub_all) <= set(names)


@pytest.mark.parametrize("name", EXCEPTIONS)
def test_exception_bases_and_docstrings_match(name: str) -> None:
    cls = _class(_tree(), name)
    runtime = getattr(_core, name)
    assert [b.id for b in cls.bases if isinstance(b, ast.Name)] == [b.__name__ for b in runtime.__bases__], name
    assert ast.get_docstring(cls) == _doc(runtime), f"{name}: docstring"
    assert not _members(cls), f"{name}: the compiled exception defines no members"


@pytest.mark.parametrize("cls_name", CLASSES)
def test_class_members_match(cls_name: str) -> None:
    """The same members, each of the same kind: property, static method or method."""
    cls = _class(_tree(), cls_name)
    members = _members(cls)
    runtime = getattr(_core, cls_name)
    assert set(members) - {"__new__"} == set(_runtime_members(runtime)), cls_name
    assert set(members) - set(_runtime_members(runtime)) == {"__new__"}, cls_name
    assert "__new__" in vars(runtime)  # pyo3 classes are constructed by __new__
    for name, attr in _runtime_members(runtime).items():
        fn = members[name]
        if _is_property(fn):
            assert inspect.isdatadescriptor(attr), f"{cls_name}.{name} is not a property at runtime"
        elif _is_staticmethod(fn):
            assert isinstance(attr, staticmethod), f"{cls_name}.{name} is not a static method at runtime"
        else:
            assert inspect.ismethoddescriptor(attr) and not inspect.isdatadescriptor(attr), (
                f"{cls_name}.{name} is not a method at runtime"
            )


@pytest.mark.parametrize("cls_name", CLASSES)
def test_class_docstrings_match(cls_name: str) -> None:
    """Class, method and property docstrings equal the compiled ones. pyo3 documents the
    constructor on the class, so the stub's ``__new__`` has none."""
    cls = _class(_tree(), cls_name)
    runtime = getattr(_core, cls_name)
    assert ast.get_docstring(cls) == _doc(runtime), f"{cls_name}: class docstring"
    members = _members(cls)
    assert ast.get_docstring(members["__new__"]) is None, f"{cls_name}.__new__: use the class docstring"
    for name, attr in _runtime_members(runtime).items():
        compiled = _doc(attr.__func__ if isinstance(attr, staticmethod) else attr)
        assert ast.get_docstring(members[name]) == compiled, f"{cls_name}.{name}: docstring"


@pytest.mark.parametrize("cls_name", CLASSES)
def test_method_parameters_match_text_signatures(cls_name: str) -> None:
    """Parameter names, kinds and defaults in the stub equal the compiled `__text_signature__`:
    the class's for ``__new__``, each method's own (properties have none)."""
    runtime = getattr(_core, cls_name)
    members = _members(_class(_tree(), cls_name))
    new = members["__new__"]
    assert new.args.args[0].arg == "cls"
    assert runtime.__text_signature__ is not None, f"{cls_name}: no constructor signature"
    assert _stub_parameters(new, skip_first=True) == _runtime_parameters(runtime), f"{cls_name}.__new__"
    for name in _runtime_members(runtime):
        fn = members[name]
        if _is_property(fn):
            continue
        target = getattr(runtime, name)
        assert target.__text_signature__ is not None, f"{cls_name}.{name}: no text signature"
        static = _is_staticmethod(fn)
        if not static:
            assert fn.args.args[0].arg == "self", f"{cls_name}.{name}"
        stub = _stub_parameters(fn, skip_first=not static)
        assert stub == _runtime_parameters(target, method=not static), f"{cls_name}.{name}"


@pytest.mark.parametrize("name", FUNCTIONS)
def test_functions_match(name: str) -> None:
    fn = _top_level_names(_tree())[name]
    assert isinstance(fn, ast.FunctionDef), name
    runtime = getattr(_core, name)
    assert runtime.__text_signature__ is not None, f"{name}: no text signature"
    assert _stub_parameters(fn, skip_first=False) == _runtime_parameters(runtime), name
    assert ast.get_docstring(fn) == _doc(runtime), f"{name}: docstring"


def _compiled_docstrings() -> dict[str, str]:
    """Every docstring of the compiled module's public API, by dotted name: functions,
    exceptions, classes and the members ``_runtime_members`` lists."""
    out: dict[str, str] = {}
    for name in PUBLIC:
        obj = getattr(_core, name)
        if (doc := _doc(obj)) is not None:
            out[name] = doc
        if name in CLASSES:
            for member, attr in _runtime_members(obj).items():
                if (doc := _doc(attr.__func__ if isinstance(attr, staticmethod) else attr)) is not None:
                    out[f"{name}.{member}"] = doc
    return out


def _stub_docstrings(tree: ast.Module) -> dict[str, str | None]:
    """The docstring (None when absent) of every public function, class and class member the
    stub declares, by dotted name (constructors left out: they have none)."""
    out: dict[str, str | None] = {}
    for name, node in _top_level_names(tree).items():
        if name.startswith("_") or not isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            continue
        out[name] = ast.get_docstring(node)
        if isinstance(node, ast.ClassDef):
            for member in _members(node):
                if member != "__new__":
                    out[f"{name}.{member}"] = ast.get_docstring(_members(node)[member])
    return out


def _runtime_names() -> set[str]:
    """Dotted names of the compiled module's public API, documented or not."""
    names = set(PUBLIC)
    for cls in CLASSES:
        names |= {f"{cls}.{m}" for m in _runtime_members(getattr(_core, cls))}
    return names


def test_every_compiled_docstring_is_in_the_stub_and_vice_versa() -> None:
    """One inventory of the whole API, every difference listed at once: each public function,
    class, exception, method and property is documented, declared in the stub with that
    docstring word for word, and each stub entry names one of them."""
    compiled, stub, names = _compiled_docstrings(), _stub_docstrings(_tree()), _runtime_names()
    problems = {
        "undocumented in the compiled module": sorted(names - compiled.keys()),
        "missing from the stub": sorted(names - stub.keys()),
        "not in the compiled module": sorted(stub.keys() - names),
        "stub docstring differs or is missing": sorted(
            n for n in compiled.keys() & stub.keys() if stub[n] != compiled[n]
        ),
    }
    assert not any(problems.values()), (
        f"{len(names)} public names: {problems} (python py/tools/sync_stub_docstrings.py copies "
        "the compiled docstrings into the stub)"
    )


def test_stub_classes_declare_only_methods_and_properties() -> None:
    """A compiled class's stub body is its docstring and ``def``s: an attribute declared some
    other way (``name: str``) would escape the member checks above."""
    tree = _tree()
    for name in [*CLASSES, *EXCEPTIONS]:
        cls = _class(tree, name)
        body = cls.body[1:] if ast.get_docstring(cls) is not None else cls.body
        others = [ast.unparse(n) for n in body if not isinstance(n, ast.FunctionDef)]
        assert not others, f"{name}: {others}"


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


def _typed_dict_keys(tree: ast.Module, name: str) -> set[str]:
    return {
        n.target.id
        for n in _class(tree, name).body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
    }


def test_timings_typed_dict_has_the_compiled_keys() -> None:
    sim = _core.Simulator("office", {"world": {"width": 6.0, "height": 6.0}})
    sim.reset(0)
    assert _typed_dict_keys(_tree(), "_Timings") == set(sim.timings()), "_Timings keys"


def _instances() -> dict[str, Any]:
    sim = _core.Simulator("office", {"lidar": {"beams": 30}})
    sim.reset(0)
    return {
        "Simulator": sim,
        "VectorSimulator": _core.VectorSimulator("office", 2, 1, {"lidar": {"beams": 30}}),
        "TeamPolicy": _core.TeamPolicy(),
        "NearestFrontierPolicy": _core.NearestFrontierPolicy(),
    }


IMMUTABLE = (int, float, str, bool, tuple, Path, type(None))


def test_properties_and_methods_follow_the_rule() -> None:
    """A property is an O(1) read of an immutable value (number, string, bool, tuple, path or
    None); a method without arguments builds something per call (an array, list or dict)."""
    instances = _instances()
    assert set(instances) == set(CLASSES), "a compiled class without an instance here"
    for cls_name, obj in instances.items():
        for name, attr in _runtime_members(getattr(_core, cls_name)).items():
            if name.startswith("_"):
                continue
            if inspect.isdatadescriptor(attr):
                value = getattr(obj, name)
                assert isinstance(value, IMMUTABLE), f"{cls_name}.{name} is a property of type {type(value).__name__}"
                continue
            method = getattr(obj, name)
            try:
                parameters = inspect.signature(method).parameters
            except (TypeError, ValueError):
                continue
            if parameters:
                continue  # takes arguments (a robot index, options): a method whatever it returns
            value = method()
            assert not isinstance(value, (int, float, str, bool)), (
                f"{cls_name}.{name}() returns a {type(value).__name__}: a scalar read is a property"
            )
