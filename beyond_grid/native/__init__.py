"""The native engine's kernels (numba, IEEE float64: no fastmath, no parallel).

`geometry`: a level's static tables (`NativeWorld`) and World's rays, tests
and moves on them; `state`: the native state (`NativeState`, built from a
`State`); `vm`: the interpreter for `dsl.bytecode` programs over it; `rng`:
the original's PCG32 over a uint64 pair; `frame`: the engine side of a
frame (turns, moves, physics, contacts, follows, destroys, creates).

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


def free_kernel(**options):
    """numba's `njit` as this package's kernels take it: cached on disk, no
    GIL, IEEE arithmetic (no fastmath), and without numba's reference
    counting (`_nrt=False`): with it, every array a kernel touches or
    passes on costs atomic increments and decrements, which were a third
    of a native frame. Such a kernel must not allocate (numba refuses to
    compile it from a cold cache otherwise: check an edit with
    NUMBA_CACHE_DIR=$(mktemp -d)); the caller hands it scratch arrays."""
    from numba import njit
    opts: dict = {"cache": True, "nogil": True, "_nrt": False, **options}
    return njit(**opts)


def cached(kernel) -> bool:
    """Whether numba's on-disk cache holds `kernel` (a warm start: loading
    it takes a fraction of a second; compiling, tens of seconds)."""
    index = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    return index is not None and os.path.exists(index._index_path)


# module name -> the source hashes its kernels are keyed on (so a module
# depending on it is keyed on them too: the keys are transitive)
_STAMPS: dict[str, dict[str, bytes]] = {}


def cache_depends_on(namespace: dict, *modules) -> None:
    """Key the on-disk cache of every cached kernel defined in `namespace` (a
    module's globals) on the source files of `modules` too.

    numba keys a cached kernel on its own source file only (a hash of its
    contents), yet a kernel is compiled together with the kernels it calls
    and the module constants it reads: a kernel calling into another
    module's would go on loading the old machine code after that module was
    edited. With the modules' hashes added to the kernel's stamp, an edit to
    any of them makes the cached entry stale and the kernel compiles again.
    The keys are transitive: a listed module that called this itself brings
    its own dependencies' hashes along. Call it at the end of the module,
    before any kernel runs. (numba 0.68's
    cache internals, the pinned version; where they differ this does
    nothing.)"""
    import hashlib

    from numba.core.dispatcher import Dispatcher

    extra: dict[str, bytes] = {}
    for m in modules:
        with open(m.__file__, "rb") as f:
            extra[os.path.basename(m.__file__)] = hashlib.sha256(f.read()).digest()
        extra.update(_STAMPS.get(m.__name__, {}))    # what that module's kernels depend on, in turn
    _STAMPS[namespace["__name__"]] = extra
    stamp = tuple(sorted(extra.items()))
    for obj in list(namespace.values()):
        if not isinstance(obj, Dispatcher) or obj.py_func.__module__ != namespace["__name__"]:
            continue
        index = getattr(getattr(obj, "_cache", None), "_cache_file", None)
        if index is not None and hasattr(index, "_source_stamp"):
            index._source_stamp = (index._source_stamp, stamp)
