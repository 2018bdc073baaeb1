"""Where the `granhet` command is, for the tests that run it.

`GRANHET_BIN` names it (scripts/test.sh sets it, and a missing binary is then a
failure); otherwise it is looked for under `CARGO_TARGET_DIR` or `target/`, and the
tests that need it are skipped when it has not been built.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def granhet_bin() -> Path:
    named = os.environ.get("GRANHET_BIN")
    if named:
        path = Path(named)
        if not path.exists():
            pytest.fail(f"GRANHET_BIN={named} does not exist")
        return path
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    path = target / "release" / "granhet"
    if not path.exists():
        pytest.skip(f"granhet binary not built at {path} (set GRANHET_BIN)")
    return path
