"""The native engine's kernels (numba, IEEE float64: no fastmath, no parallel).

`geometry`: a level's static tables (`NativeWorld`) and World's rays, tests
and moves on them; `state`: the native state (`NativeState`, built from a
`State`); `vm`: the interpreter for `dsl.bytecode` programs over it.

Compiled once per machine into numba's on-disk cache. Where that cache goes:
`NUMBA_CACHE_DIR` if set; else next to these sources when their folder is
writable (numba's default); else a user cache, ~/.cache/beyond-grid/numba
(or under $XDG_CACHE_HOME), so an installed, read-only package still
compiles only once. This runs before numba is imported by anything here.
"""
from __future__ import annotations

import os
import sys


def _cache_dir() -> str | None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    here = os.path.dirname(os.path.abspath(__file__))
    pycache = os.path.join(here, "__pycache__")
    if os.access(pycache if os.path.isdir(pycache) else here, os.W_OK):
        return None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "beyond-grid", "numba")


_DIR = _cache_dir()
if _DIR is not None:
    os.makedirs(_DIR, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = _DIR
    if "numba" in sys.modules:          # imported before us: point its config at the directory too
        import numba
        numba.config.CACHE_DIR = _DIR  # type: ignore[attr-defined]
