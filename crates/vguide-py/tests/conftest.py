"""Shared fixtures: the repository, the `vguide` binary the CLI comparisons run, scratch dirs."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `vguide` binary: $VGUIDE_BIN, else target/release or target/debug of the repo."""
    given = os.environ.get("VGUIDE_BIN")
    candidates = [Path(given)] if given else [REPO / "target" / p / "vguide" for p in ("release", "debug")]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(f"no vguide binary among {candidates}: build it (cargo build -p vguide-cli) or set VGUIDE_BIN")


def run(cli: Path, *args: str) -> subprocess.CompletedProcess:
    done = subprocess.run([str(cli), *args], capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0, f"vguide {' '.join(args)}:\n{done.stdout}\n{done.stderr}"
    return done
