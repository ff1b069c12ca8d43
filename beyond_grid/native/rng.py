"""The original's PCG32 as numba functions, bit for bit `beyond_grid.rng.PCG32`.

The generator is a uint64 array of two, (state, inc), changed in place: a
native state holds one (`NativeState.rng`), and a kernel draws from it
without a Python object. Every draw is the reference's, operation for
operation: uint64 wrap-around for the LCG step, the XSH-RR output, the same
rejection threshold for `next_int`, and the float32 roundings as
`rng.f32` makes them (the float64 result rounded to float32 by
`np.float32`, round-to-nearest-even like the C cast behind struct.pack;
+-inf beyond float32's range in both). `direction` takes math.cos/sin of the
float64 angle as Python's math module does (both call the C library's
cos/sin) and rounds them to float32.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from beyond_grid import rng as _rng
from beyond_grid.native import cache_depends_on
from beyond_grid.rng import MULTIPLIER, PCG32, STREAM, TAU32

_MUL = np.uint64(MULTIPLIER)
_U32 = np.uint64(0xFFFFFFFF)
_S18 = np.uint64(18)
_S27 = np.uint64(27)
_S59 = np.uint64(59)
_S8 = np.uint64(8)
_S1 = np.uint64(1)
_S31 = np.uint64(31)
_S32 = np.uint64(32)
_SINGLE = 1.0 / (1 << 24)
_TAU32 = float(TAU32)
_STREAM_INC = np.uint64(((STREAM << 1) | 1) & ((1 << 64) - 1))


@njit(cache=True, nogil=True)
def f32(x):
    """rng.f32: x rounded to float32, as a float64."""
    return np.float64(np.float32(x))


@njit(cache=True, nogil=True)
def next_uint(g):
    """PCG32.next_uint: one LCG step, the XSH-RR output of the old state."""
    old = g[0]
    g[0] = old * _MUL + g[1]              # uint64: wraps mod 2^64
    x = (((old >> _S18) ^ old) >> _S27) & _U32
    rot = old >> _S59
    return np.int64(((x >> rot) | (x << ((_S32 - rot) & _S31))) & _U32)


@njit(cache=True, nogil=True)
def seed(g, s):
    """PCG32(s) into g: pcg32_srandom (state 0, a step, add the seed, a step).
    s: the seed's low 64 bits as a uint64."""
    g[1] = _STREAM_INC
    g[0] = np.uint64(0)
    next_uint(g)
    g[0] = g[0] + s
    next_uint(g)


@njit(cache=True, nogil=True)
def next_int(g, n):
    """Next(n): uniform in [0, n), draws below (2^32 - n) % n thrown away. n > 0."""
    threshold = ((np.int64(1) << 32) - n) % n
    while True:
        r = next_uint(g)
        if r >= threshold:
            return r % n


@njit(cache=True, nogil=True)
def next_single(g):
    return (next_uint(g) >> 8) * _SINGLE


@njit(cache=True, nogil=True)
def next_bool(g):
    return (next_uint(g) & 1) == 0


@njit(cache=True, nogil=True)
def uniform(g, lo, hi):
    """lo + (hi - lo) * NextSingle, each step rounded to float32."""
    lo = f32(lo)
    return f32(lo + f32(f32(f32(hi) - lo) * next_single(g)))


@njit(cache=True, nogil=True)
def direction(g):
    """(cos a, sin a) in float32 for a = NextSingle * Tau in float32."""
    a = f32(next_single(g) * _TAU32)
    return f32(math.cos(a)), f32(math.sin(a))


@njit(cache=True, nogil=True)
def pick(g, n):
    """FRandom over n items: int(n * NextSingle) with a float32 product."""
    return np.int64(f32(n * next_single(g)))


# --- conversions --------------------------------------------------------------------------------

def from_pcg(p: PCG32) -> np.ndarray:
    """The generator's (state, inc) as the native uint64 pair (a copy)."""
    return np.array([p.state, p.inc], dtype=np.uint64)


def to_pcg(g: np.ndarray) -> PCG32:
    return PCG32.from_state(int(g[0]), int(g[1]))


def new(s: int) -> np.ndarray:
    """PCG32(s) as a native pair."""
    g = np.zeros(2, dtype=np.uint64)
    seed(g, np.uint64(s & ((1 << 64) - 1)))
    return g


KERNELS = (f32, next_uint, seed, next_int, next_single, next_bool, uniform, direction, pick)


# the kernels read beyond_grid.rng's constants: an edit there compiles them again
cache_depends_on(globals(), _rng)
