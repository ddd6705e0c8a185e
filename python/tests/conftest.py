"""Shared set-up of the Python API tests: the repository root as working directory, the pvsim binary."""

import os
import pathlib
import sys

import pytest

# One rasteriser thread per llvmpipe context, as `pvsim sweep --jobs` sets it: two episodes in two
# threads then share the cores instead of four rasteriser threads fighting over two (read when the
# process's first renderer is made, so here, before any test makes one).
os.environ.setdefault("LP_NUM_THREADS", "1")

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "python" / "examples"
sys.path.insert(0, str(EXAMPLES))
sys.path.insert(0, str(REPO / "python"))  # pvsim_gym.py, when PYTHONPATH holds only the module


@pytest.fixture(autouse=True)
def in_repository(monkeypatch):
    """Relative spec paths resolve as they do for `pvsim` run from the repository root."""
    monkeypatch.chdir(REPO)


@pytest.fixture(scope="session")
def pvsim_binary():
    """The pvsim executable of the same build as the module."""
    binary = os.environ.get("PVSIM_BINARY", str(REPO / "build" / "pvsim"))
    if not os.access(binary, os.X_OK):
        pytest.fail(f"no pvsim binary at {binary} (set PVSIM_BINARY)")
    return binary
