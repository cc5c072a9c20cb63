"""What a model folder written by ``frontier-gym train`` holds: the names of its files and the
version of its record."""

from __future__ import annotations

MODEL_FILE = "model.zip"
POLICY_FILE = "policy.pt"
META_FILE = "train.json"
#: Version of ``train.json``'s layout; 1 is the first to name a weights-only policy file.
META_FORMAT = 1
