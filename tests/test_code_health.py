"""ruff and mypy, as configured in pyproject.toml, are clean (both are in the
dev extra, so these run wherever the tests do)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def tool(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=timeout)


def test_ruff_is_clean():
    r = tool("ruff", "check", ".", "--output-format", "concise", "--no-cache")
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]


@pytest.mark.slow               # about a minute from a cold cache on two cores
def test_mypy_is_clean():
    r = tool("mypy")
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
