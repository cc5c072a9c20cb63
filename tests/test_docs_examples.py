"""Every ```python block of README.md and docs/**/*.md runs as written, each in its own interpreter.

Test ids are ``<file>:<line>``; blocks that use Ray get the suffix ``-rllib``: they live in the
``rllib`` extra's own environment (RLlib pins its gymnasium), where CI runs them with
``-k rllib``.

Each page declares the install its blocks need in an HTML comment near its top:
``<!-- install: sb3 plot -->`` means ``pip install "frontier-gym[sb3,plot]"``,
``<!-- install: base -->`` the base install, and packages no extra installs follow ``; pip:``
(``<!-- install: sb3 multi; pip: supersuit -->``; the page must show that ``pip install``).
A static test checks that every third-party module a block imports is covered by the
declaration, so a reader who installs what the page says can run its blocks.

A block that must not run carries the marker comment ``# docs: not run`` on its first line
(the list of such blocks is asserted, so it stays short).
"""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import frontier_gym

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
MKDOCS_YML = ROOT / "mkdocs.yml"
PYPROJECT = ROOT / "pyproject.toml"
SKIP_MARKER = "# docs: not run"
#: Blocks allowed to carry SKIP_MARKER, as "<file>:<line>" (none: every example runs).
ALLOWED_SKIPS: list[str] = []
#: Seconds one block may take (the slowest trains PPO for a few hundred steps; two busy cores).
TIMEOUT = 240
#: Seconds for a block with Ray: it starts a local cluster and env-runner processes before one
#: PPO iteration, which on two busy cores took longer than TIMEOUT.
RAY_TIMEOUT = 600
#: Pages under docs/ deliberately left out of mkdocs.yml's nav (path relative to docs/).
NOT_IN_NAV: set[str] = set()
#: Pages the build generates (docs/hooks.py): in the nav, not on disk.
GENERATED = {"reference/config.md"}

#: Extras a page may declare: the user-facing ones of pyproject.toml (``test`` and ``docs`` are
#: the project's own tooling, not something an example should need).
USER_EXTRAS = {"sb3", "plot", "multi", "human", "rllib"}
#: Modules of the base install (``frontier_gym`` itself, and its dependencies).
BASE_MODULES = {"frontier_gym", "numpy", "gymnasium", "tqdm", "PIL"}
#: Import names of distributions whose module is not the distribution's name.
MODULE_OF_DIST = {"pillow": "PIL", "opencv-python-headless": "cv2", "opencv-python": "cv2", "ray": "ray"}
#: Modules an extra brings without listing them (stable-baselines3 requires PyTorch).
IMPLIED = {"sb3": {"torch"}}
#: Modules no example may need: OpenCV comes with no extra (Gymnasium's ResizeObservation
#: imports it too, so the name of that wrapper counts as an import of cv2).
FORBIDDEN_MODULES = {"cv2"}
#: frontier_gym submodules (and names in them) that need extras: each value lists alternatives,
#: any one of which (a set of extras) suffices. Matched as dotted-name prefixes.
SUBMODULE_EXTRAS: dict[str, list[set[str]]] = {
    "frontier_gym.sb3.TeamVecEnv": [{"sb3", "multi"}],
    "frontier_gym.sb3": [{"sb3"}],
    "frontier_gym.train": [{"sb3"}],
    "frontier_gym.training": [{"sb3"}],
    "frontier_gym.extractor": [{"sb3"}],
    "frontier_gym.row_policy": [{"sb3"}],
    "frontier_gym.imitation": [{"sb3"}],
    "frontier_gym.multi": [{"multi"}, {"rllib"}],
    "frontier_gym.envs.parallel": [{"multi"}, {"rllib"}],
    "frontier_gym.envs.hotel_v0": [{"multi"}, {"rllib"}],
    "frontier_gym.envs.warehouse_v0": [{"multi"}, {"rllib"}],
    "frontier_gym.rllib": [{"rllib"}],
    "frontier_gym.train_rllib": [{"rllib"}],
}
#: Calls and strings that need an extra without importing anything: (regex, alternatives, why).
USAGE_EXTRAS: list[tuple[str, list[set[str]], str]] = [
    (r"\bparallel_env\(", [{"multi"}, {"rllib"}], "the PettingZoo env"),
    (r"\bTeamVecEnv\b", [{"sb3", "multi"}], "TeamVecEnv's worlds are the PettingZoo env"),
    (r"""render_mode\s*=\s*["']human["']""", [{"human"}], "a pygame window"),
    (r"""["']model:""", [{"sb3"}], "a trained model (PyTorch, sb3-contrib)"),
]


# --------------------------------------------------------------------------------------------
# Pages and blocks


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


def _rel(page: Path) -> str:
    return page.relative_to(ROOT).as_posix()


_FENCE = re.compile(r"^(?P<indent>[ \t]*)```python[^\n]*\n(?P<code>.*?)^(?P=indent)```[ \t]*$", flags=re.S | re.M)


def _blocks(page: Path) -> list[tuple[int, str]]:
    """(line number, code) of each ```python block (fences may be indented, inside lists)."""
    text = page.read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(text):
        indent = m.group("indent")
        lines = m.group("code").splitlines(keepends=True)
        code = "".join(line[len(indent):] if line.startswith(indent) else line for line in lines)
        out.append((text.count("\n", 0, m.start()) + 1, code))
    return out


BLOCKS = [(_rel(page), line, code) for page in _pages() for line, code in _blocks(page)]


def _needs_ray(code: str) -> bool:
    """Whether a block needs the ``rllib`` extra, which lives in its own environment (RLlib
    pins its gymnasium): CI runs those blocks there, ``-k rllib``."""
    return "frontier_gym.rllib" in code or re.search(r"^\s*(import|from) ray\b", code, flags=re.M) is not None


IDS = [f"{page}:{line}-rllib" if _needs_ray(code) else f"{page}:{line}" for page, line, code in BLOCKS]


# --------------------------------------------------------------------------------------------
# What a page declares, what a block needs


_INSTALL = re.compile(r"<!--\s*install:(?P<spec>.*?)-->", flags=re.S)


def _declaration(page: Path) -> tuple[set[str], set[str]] | None:
    """(extras, extra pip packages) a page declares, or None without a declaration."""
    m = _INSTALL.search(page.read_text(encoding="utf-8"))
    if m is None:
        return None
    extras_part, _, pip_part = m.group("spec").partition(";")
    extras = set(extras_part.split()) - {"base"}
    pip = set(pip_part.strip().removeprefix("pip:").split()) if pip_part.strip() else set()
    return extras, pip


def _optional_dependencies() -> dict[str, list[str]]:
    """pyproject.toml's [project.optional-dependencies] (tomllib from Python 3.11; before, a
    reader of that table's lists of quoted strings, each list closed at the end of a line)."""
    text = PYPROJECT.read_text(encoding="utf-8")
    try:
        import tomllib
    except ImportError:  # Python 3.10
        table = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
        table = re.sub(r"#.*", "", table)
        return {
            name: re.findall(r'"([^"]+)"', body)
            for name, body in re.findall(r"^(\w+)\s*=\s*\[(.*?)\][ \t]*$", table, flags=re.S | re.M)
        }
    return tomllib.loads(text)["project"]["optional-dependencies"]


def _module_of(requirement: str) -> str:
    dist = re.match(r"[A-Za-z0-9_.-]+", requirement).group(0).lower()  # type: ignore[union-attr]
    return MODULE_OF_DIST.get(dist, dist.replace("-", "_"))


def _extras_of_modules() -> dict[str, set[str]]:
    """Top-level module -> the user extras that install it."""
    out: dict[str, set[str]] = {}
    for extra, requirements in _optional_dependencies().items():
        if extra not in USER_EXTRAS:
            continue
        for module in {_module_of(r) for r in requirements} | IMPLIED.get(extra, set()):
            out.setdefault(module, set()).add(extra)
    return out


def _imported_names(code: str) -> set[str]:
    """Dotted names a block imports: ``import a.b`` gives a.b; ``from a.b import c`` gives a.b
    and a.b.c (c may be a submodule or a name in a.b)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def _requirements(code: str) -> list[tuple[str, list[set[str]] | None]]:
    """(what, alternatives) for every need of a block beyond the standard library; alternatives
    None: a third-party module no extra installs (it must be declared after ``pip:``)."""
    extras_of = _extras_of_modules()
    needs: list[tuple[str, list[set[str]] | None]] = []
    names = _imported_names(code)
    for top in sorted({name.split(".")[0] for name in names}):
        if top in sys.stdlib_module_names or top in BASE_MODULES:
            continue
        needs.append((f"module {top}", [{extra} for extra in sorted(extras_of[top])] if top in extras_of else None))
    for name in sorted(names):
        for prefix, alternatives in SUBMODULE_EXTRAS.items():
            if name == prefix or name.startswith(prefix + "."):
                needs.append((name, alternatives))
    for pattern, alternatives, why in USAGE_EXTRAS:
        if re.search(pattern, code):
            needs.append((why, alternatives))
    return needs


# --------------------------------------------------------------------------------------------
# Static tests


def test_the_docs_have_python_examples_and_skip_none() -> None:
    pages_with_blocks = {page for page, _, _ in BLOCKS}
    assert "README.md" in pages_with_blocks and len(pages_with_blocks) >= 10
    assert len(BLOCKS) >= 20
    skipped = [f"{page}:{line}" for page, line, code in BLOCKS if code.startswith(SKIP_MARKER)]
    assert skipped == ALLOWED_SKIPS, f"blocks marked {SKIP_MARKER!r}: {skipped}"


@pytest.mark.parametrize("page", [p for p in _pages() if _blocks(p)], ids=_rel)
def test_each_page_with_examples_declares_its_install(page: Path) -> None:
    declared = _declaration(page)
    assert declared is not None, f"{_rel(page)} has Python blocks but no '<!-- install: ... -->' comment"
    extras, pip = declared
    assert extras <= USER_EXTRAS, f"{_rel(page)} declares unknown extras {sorted(extras - USER_EXTRAS)}"
    text = page.read_text(encoding="utf-8")
    for package in pip:
        # The reader is told how to get it: a pip install line naming the package.
        assert re.search(rf"pip install[^\n`]*\b{re.escape(package)}\b", text), (
            f"{_rel(page)} declares pip package {package!r} but never shows 'pip install ... {package}'"
        )


def test_the_module_map_agrees_with_pyproject() -> None:
    extras_of = _extras_of_modules()
    assert USER_EXTRAS <= set(_optional_dependencies())
    for module, extra in [
        ("stable_baselines3", "sb3"), ("sb3_contrib", "sb3"), ("torch", "sb3"), ("matplotlib", "plot"),
        ("pettingzoo", "multi"), ("pygame", "human"), ("ray", "rllib"),
    ]:
        assert extra in extras_of.get(module, set()), f"{module} should come with the {extra!r} extra"
    assert not FORBIDDEN_MODULES & set(extras_of)


@pytest.mark.parametrize(("page", "line", "code"), BLOCKS, ids=IDS)
def test_block_needs_only_what_its_page_declares(page: str, line: int, code: str) -> None:
    declared = _declaration(ROOT / page)
    extras, pip = declared if declared is not None else (set(), set())
    imported_tops = {name.split(".")[0] for name in _imported_names(code)}
    forbidden = sorted(FORBIDDEN_MODULES & imported_tops)
    assert not forbidden, f"{page}:{line} imports {forbidden}, which no extra of frontier-gym installs"
    assert "ResizeObservation" not in code, (
        f"{page}:{line} uses gymnasium's ResizeObservation, which needs OpenCV (no extra installs it)"
    )
    missing = []
    for what, alternatives in _requirements(code):
        if alternatives is None:
            module = what.removeprefix("module ")
            if module not in {p.replace("-", "_").lower() for p in pip}:
                missing.append(f"{what}: no extra installs it; declare it after 'pip:' and show its install")
        elif not any(alternative <= extras for alternative in alternatives):
            wanted = " or ".join("[" + ",".join(sorted(a)) + "]" for a in alternatives)
            missing.append(f"{what} needs {wanted}")
    assert not missing, f"{page}:{line} (declared: {sorted(extras)}, pip: {sorted(pip)}):\n" + "\n".join(missing)


def _nav_pages() -> set[str]:
    """docs-relative .md paths named in mkdocs.yml, comment lines and comments left out."""
    pages: set[str] = set()
    for raw in MKDOCS_YML.read_text(encoding="utf-8").splitlines():
        line = raw.split(" #", 1)[0]
        if line.lstrip().startswith("#"):
            continue
        pages.update(re.findall(r"([\w./-]+\.md)\s*$", line))
    return pages


def test_every_docs_page_is_in_the_nav() -> None:
    on_disk = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    nav = _nav_pages()
    assert not (nav - on_disk - GENERATED), f"mkdocs.yml names pages that do not exist: {sorted(nav - on_disk - GENERATED)}"
    assert GENERATED <= nav and not (GENERATED & on_disk), "generated pages are in the nav and not in docs/"
    missing = on_disk - nav - NOT_IN_NAV
    assert not missing, f"pages in docs/ but not in mkdocs.yml's nav (add them, or to NOT_IN_NAV): {sorted(missing)}"


# --------------------------------------------------------------------------------------------
# Running the blocks


@pytest.mark.parametrize(("page", "line", "code"), BLOCKS, ids=IDS)
def test_docs_block_runs(page: str, line: int, code: str, tmp_path: Path) -> None:
    where = f"{page}:{line}"
    if code.startswith(SKIP_MARKER):
        pytest.skip(f"block {where} is marked {SKIP_MARKER!r}")
    if _needs_ray(code) and importlib.util.find_spec("ray") is None:
        if os.environ.get("FRONTIER_GYM_REQUIRE_RAY"):
            pytest.fail(f"block {where} needs Ray, which this environment lacks")
        pytest.skip("needs the rllib extra (pip install 'frontier-gym[rllib]'); CI runs it in its RLlib environment")
    absent = sorted(
        top
        for top in {name.split(".")[0] for name in _imported_names(code)}
        if top not in sys.stdlib_module_names and importlib.util.find_spec(top) is None
    )
    if absent:
        # A clear message rather than the block's traceback: the test environment (the `test`
        # extra) lacks a package the page's install line brings.
        pytest.fail(f"block {where} imports {absent}, which this environment lacks (see the page's install line)")
    package_root = str(Path(frontier_gym.__file__).resolve().parents[1])
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([package_root, os.environ.get("PYTHONPATH", "")]),
        # Plots go to files, whatever display the machine has.
        "MPLBACKEND": "Agg",
    }
    script = tmp_path / f"{Path(page).stem}_line{line}.py"
    script.write_text(code, encoding="utf-8")
    result = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=RAY_TIMEOUT if _needs_ray(code) else TIMEOUT,
    )
    assert result.returncode == 0, f"block {where} failed:\n{result.stderr[-3000:]}"
