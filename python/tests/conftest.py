"""Locations the tests need; a missing one FAILS the test with how to provide it (never a skip).

- the shared test data: ``$STARDEC_SHARED`` or ``../shared`` next to the checkout (the
  same place the cargo tests read);
- the CLI, to compare files with: ``$STARDEC_BIN``, or ``release/stardec`` under
  ``$CARGO_TARGET_DIR`` or the checkout's ``target/`` (``cargo build --release`` makes it).
"""

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def shared() -> Path:
    d = Path(os.environ.get("STARDEC_SHARED", REPO.parent / "shared"))
    if not (d / "models").is_dir():
        pytest.fail(f"the shared test data is missing: no {d / 'models'} "
                    "(put shared/ next to the checkout or set STARDEC_SHARED)")
    return d


@pytest.fixture(scope="session")
def cli() -> str:
    cands = []
    if os.environ.get("STARDEC_BIN"):
        cands.append(Path(os.environ["STARDEC_BIN"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "stardec")
    cands.append(REPO / "target" / "release" / "stardec")
    for c in cands:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    found = shutil.which("stardec")
    if found:
        return found
    pytest.fail("the stardec CLI is missing (looked at "
                + ", ".join(str(c) for c in cands)
                + "): run `cargo build --release` at the repository root or set STARDEC_BIN")
