"""beyond_grid.native.cache_depends_on: a cached kernel that calls another
module's kernel compiles again once that module is edited. Two throwaway
modules in a temporary folder, each run in a fresh interpreter with its own
numba cache: without the call the caller keeps the edited callee's old code
(numba's own rule, the reason for the call; should a numba release key
callees itself, that case fails and the call can go); with it, the new code."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CALLEE = """
from numba import njit

@njit(cache=True)
def f(x):
    return x + {k}
"""

CALLER = """
from numba import njit
import callee
{guard}

@njit(cache=True)
def g(x):
    return callee.f(x) * 2.0

{call}
"""


def run(folder: Path) -> str:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "cache"),
               PYTHONPATH=os.pathsep.join([str(folder), str(ROOT)]))
    r = subprocess.run([sys.executable, "-c", "import caller; print(caller.g(1.0))"], cwd=folder,
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.strip()


@pytest.mark.parametrize("guarded", [False, True])
def test_an_edited_callee_recompiles_its_cached_caller(tmp_path, guarded):
    guard, call = ("from beyond_grid.native import cache_depends_on",
                   "cache_depends_on(globals(), callee)") if guarded else ("", "")
    (tmp_path / "caller.py").write_text(textwrap.dedent(CALLER.format(guard=guard, call=call)))
    callee = tmp_path / "callee.py"
    callee.write_text(CALLEE.format(k="1.0"))
    assert run(tmp_path) == "4.0"
    callee.write_text(CALLEE.format(k="5.0"))
    assert run(tmp_path) == ("12.0" if guarded else "4.0")


BASE = "K = {k}\n"

MIDDLE = """
from numba import njit
import base
from beyond_grid.native import cache_depends_on

@njit(cache=True)
def f(x):
    return x + base.K

cache_depends_on(globals(), base)
"""

TOP = """
from numba import njit
import callee
from beyond_grid.native import cache_depends_on

@njit(cache=True)
def g(x):
    return callee.f(x) * 2.0

cache_depends_on(globals(), callee)
"""


def test_the_keys_are_transitive(tmp_path):
    """caller -> callee -> a constants module: an edit two modules down
    recompiles the caller, which lists only the callee."""
    (tmp_path / "base.py").write_text(BASE.format(k="1.0"))
    (tmp_path / "callee.py").write_text(textwrap.dedent(MIDDLE))
    (tmp_path / "caller.py").write_text(textwrap.dedent(TOP))
    assert run(tmp_path) == "4.0"
    (tmp_path / "base.py").write_text(BASE.format(k="5.0"))
    assert run(tmp_path) == "12.0"
