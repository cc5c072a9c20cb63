"""What a model folder written by ``frontier-gym train`` holds: the names of its files and the
version of its record."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

MODEL_FILE = "model.zip"
POLICY_FILE = "policy.pt"
META_FILE = "train.json"
#: Version of ``train.json``'s layout; 1 is the first to name a weights-only policy file.
META_FORMAT = 1

#: Largest ``train.json`` read (a record of a few kB).
MAX_META_BYTES = 1 << 20
#: Largest ``policy.pt`` read (the shipped ones are under 1 MB).
MAX_POLICY_BYTES = 1 << 30


def check_regular_file(path: Path, what: str, max_bytes: int) -> None:
    """Refuse, before it is opened, a ``path`` that is not a regular file (a pipe or a device
    would block the read) or is larger than ``max_bytes``; a missing file is left to the reader."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path}: the {what} is not a regular file (a pipe or a device); allowed: a file written by frontier-gym train")
    if st.st_size > max_bytes:
        raise ValueError(f"{path}: the {what} has {st.st_size} bytes, more than the {max_bytes} allowed")


def read_record(meta_file: Path) -> Any:
    """The JSON of a run's ``train.json`` (bounded, regular file), or a ``ValueError`` naming
    the file and what is wrong with it."""
    check_regular_file(meta_file, "record of the run", MAX_META_BYTES)
    try:
        return json.loads(meta_file.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        raise ValueError(f"{meta_file}: not valid JSON ({e})") from e
    except RecursionError:
        raise ValueError(f"{meta_file}: nested too deeply to be the record of a run") from None
