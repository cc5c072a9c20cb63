"""MkDocs hooks of the site: the configuration reference is generated at build time from the
compiled schema (``docs/gen_config_reference.py``), so it cannot drift from what the loader
checks."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

GENERATOR = Path(__file__).with_name("gen_config_reference.py")


def on_files(files: Files, config: Any) -> Files:
    spec = importlib.util.spec_from_file_location("gen_config_reference", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    files.append(File.generated(config, "reference/config.md", content=module.render()))
    return files
