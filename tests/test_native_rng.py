"""The native PCG32 (beyond_grid.native.rng) against the reference
`beyond_grid.rng.PCG32`, bit for bit: the generator's state after seeding
(the original's seeds and the edges of the 64-bit range), every kind of
draw in long interleaved runs, bounded draws with small, awkward (many
rejections) and huge ranges, and the float32 roundings at their edges.

The native side draws inside numba loops (`_fill`, `_mixed`), so a long run
costs one call; the reference side is the Python class, draw by draw."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from beyond_grid.native import rng as R
from beyond_grid.rng import PCG32, f32

# the kinds of draw, as _fill's `kind` argument
UINT, INT, SINGLE, BOOL, UNIFORM, DIRECTION, PICK = range(7)

# bounds for next_int: tiny, a level's sizes, powers of two and their neighbours, the
# worst rejection rate (2^31 + 1: nearly half the draws thrown away), the largest n
BOUNDS = (1, 2, 3, 7, 10, 99, 128, 396, 1000, 65535, 65536, 65537, (1 << 31) - 1, 1 << 31,
          (1 << 31) + 1, 3 << 30, (1 << 32) - 2, (1 << 32) - 1)
SEEDS = (0, 1, 3, 4, 5, 11, 52, 1000, 2 ** 31 - 1, 2 ** 32, 2 ** 63, 2 ** 64 - 1, -1, -3)


@njit(cache=False)    # compiled afresh: a cached caller would keep a stale copy of an edited kernel
def _fill(g, kind, n, a, b):
    """n draws of one kind from g, as float64 (a pair per draw: the second
    column is direction's sin, else 0). a, b: next_int's / pick's n, uniform's lo, hi."""
    out = np.zeros((n, 2))
    for k in range(n):
        if kind == 0:
            out[k, 0] = R.next_uint(g)
        elif kind == 1:
            out[k, 0] = R.next_int(g, np.int64(a))
        elif kind == 2:
            out[k, 0] = R.next_single(g)
        elif kind == 3:
            out[k, 0] = 1.0 if R.next_bool(g) else 0.0
        elif kind == 4:
            out[k, 0] = R.uniform(g, a, b)
        elif kind == 5:
            c, s = R.direction(g)
            out[k, 0] = c
            out[k, 1] = s
        else:
            out[k, 0] = R.pick(g, np.int64(a))
    return out


@njit(cache=False)    # compiled afresh: a cached caller would keep a stale copy of an edited kernel
def _mixed(g, kinds, args):
    """One draw per entry of kinds, in order (args: (a, b) per draw), as _fill's rows."""
    n = kinds.shape[0]
    out = np.zeros((n, 2))
    for k in range(n):
        row = _fill(g, kinds[k], 1, args[k, 0], args[k, 1])
        out[k, 0] = row[0, 0]
        out[k, 1] = row[0, 1]
    return out


def ref_draw(p: PCG32, kind: int, a, b) -> tuple[float, float]:
    if kind == UINT:
        return float(p.next_uint()), 0.0
    if kind == INT:
        return float(p.next_int(int(a))), 0.0
    if kind == SINGLE:
        return p.next_single(), 0.0
    if kind == BOOL:
        return (1.0 if p.next_bool() else 0.0), 0.0
    if kind == UNIFORM:
        return p.uniform(a, b), 0.0
    if kind == DIRECTION:
        return p.direction()
    return float(p.pick(int(a))), 0.0


def ref_fill(p: PCG32, kind: int, n: int, a=0.0, b=0.0) -> np.ndarray:
    return np.array([ref_draw(p, kind, a, b) for _ in range(n)], dtype=np.float64).reshape(n, 2)


def same_bits(a, b) -> bool:
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def first_difference(a, b) -> str:
    bad = np.flatnonzero((np.asarray(a).view(np.int64) != np.asarray(b).view(np.int64)).any(axis=-1))
    k = int(bad[0]) if len(bad) else -1
    return f"draw {k}: native {a[k].tolist()} reference {b[k].tolist()}" if k >= 0 else "shapes differ"


def check_kind(seed: int, kind: int, n: int, a=0.0, b=0.0) -> None:
    p = PCG32(seed)
    g = R.new(seed)
    got = _fill(g, kind, n, float(a), float(b))
    want = ref_fill(p, kind, n, a, b)
    assert same_bits(got, want), f"seed {seed} kind {kind} ({a}, {b}): " + first_difference(got, want)
    assert (int(g[0]), int(g[1])) == p.get_state(), "the generators' states part"


# --- seeding and state ----------------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_seeding_gives_the_reference_state(seed):
    p = PCG32(seed)
    g = R.new(seed)
    assert g.dtype == np.uint64 and g.shape == (2,)
    assert (int(g[0]), int(g[1])) == (p.state, p.inc)
    assert R.to_pcg(g) == p and same_bits(R.from_pcg(p).view(np.float64), g.view(np.float64))


def test_the_pinned_first_draws_of_seed_3():
    # the reference's pinned numbers (tests/test_rng.py), from the native generator
    g = R.new(3)
    assert (int(g[0]), int(g[1])) == (0xCF81A96DC0A96A41, 0x3C6EF372FE94F82B)
    assert [R.next_uint(g) for _ in range(4)] == [430496504, 4256436113, 1632198024, 3928938118]
    assert R.next_uint(R.new(52)) == 2783615896
    g = R.new(3)
    assert [R.next_int(g, 10) for _ in range(6)] == [4, 3, 4, 8, 7, 3]
    g = R.new(3)        # n = 3 * 2^30: the threshold 2^30 rejects the first draw
    assert [R.next_int(g, 3 << 30) for _ in range(2)] == [4256436113 % (3 << 30), 1632198024]
    assert R.uniform(R.new(3), 0.0, 600.0) == 60.13963317871094
    assert R.direction(R.new(3)) == (0.8081566691398621, 0.5889676213264465)


def test_a_native_draw_continues_a_reference_generator_and_back():
    p = PCG32(7)
    for _ in range(13):
        p.next_uint()
    g = R.from_pcg(p)
    got = _fill(g, UINT, 50, 0.0, 0.0)
    assert same_bits(got, ref_fill(p, UINT, 50))
    q = R.to_pcg(g)
    assert q == p and q.next_single() == p.next_single()


# --- every kind, the quick tier --------------------------------------------------------------------

@pytest.mark.parametrize("kind", [UINT, SINGLE, BOOL, DIRECTION])
def test_plain_draws(kind):
    for seed in (3, 4, 2 ** 64 - 1):
        check_kind(seed, kind, 20_000)


@pytest.mark.parametrize("n", BOUNDS)
def test_bounded_draws(n):
    check_kind(5, INT, 4_000, n)


def test_bounded_draws_reject_what_the_reference_rejects():
    # 2^31 + 1: threshold 2^31 - 1, so about half the uints are thrown away; count them
    n = (1 << 31) + 1
    p = PCG32(9)
    uints = [p.next_uint() for _ in range(2_000)]
    threshold = ((1 << 32) - n) % n
    want = [u % n for u in uints if u >= threshold]
    g = R.new(9)
    got = [R.next_int(g, n) for _ in range(len(want))]
    assert got == want and 700 < len(want) < 1_300
    assert (int(g[0]), int(g[1])) == p.get_state()        # exactly as many steps taken


@pytest.mark.parametrize("lo,hi", [(0.0, 600.0), (-1.0, 1.0), (0.1, 0.3), (5.0, 5.0), (3.0, -2.0),
                                   (-11.5, 11.5), (1e-40, 1e-39), (0.0, 3.4028234663852886e38),
                                   (-3.4e38, 3.4e38), (1e38, 3.5e38), (0.0, 1e300)])
def test_uniform(lo, hi):
    check_kind(3, UNIFORM, 5_000, lo, hi)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 12, 100, 1 << 24, (1 << 24) + 1, 10 ** 9])
def test_pick(n):
    check_kind(4, PICK, 5_000, n)


def test_interleaved_kinds_share_one_stream():
    rs = np.random.default_rng(0)
    kinds = rs.integers(0, 7, 30_000)
    args = np.zeros((len(kinds), 2))
    for k, kind in enumerate(kinds.tolist()):
        if kind == INT:
            args[k, 0] = BOUNDS[rs.integers(len(BOUNDS))]
        elif kind == PICK:
            args[k, 0] = rs.integers(1, 1000)
        elif kind == UNIFORM:
            lo = rs.uniform(-20, 20)
            args[k] = (lo, lo + rs.uniform(0, 40))
    p = PCG32(3)
    want = np.array([ref_draw(p, int(k), a, b) for k, (a, b) in zip(kinds.tolist(), args.tolist())])
    g = R.new(3)
    got = _mixed(g, kinds.astype(np.int64), args)
    assert same_bits(got, want), first_difference(got, want)
    assert (int(g[0]), int(g[1])) == p.get_state()


# --- the float32 rounding --------------------------------------------------------------------------

def test_f32_rounds_as_the_reference():
    tiny = 2.0 ** -149                            # float32's least subnormal
    big = 3.4028234663852886e38                   # float32's largest
    half_ulp = 2.0 ** 103                          # half an ulp at float32's largest (2^104 / 2)
    xs = [0.0, -0.0, 1.0, -1.0, 0.1, 1 / 3, math.pi, 2 * math.pi, 1e-30, 1e-45, tiny, tiny / 2,
          tiny * 0.75, tiny * 1.5, -tiny * 2.5, big, -big, big + half_ulp * 0.999, big + half_ulp,
          -(big + half_ulp), 1e39, -1e39, 1e308, math.inf, -math.inf,
          1.0 + 2.0 ** -24, 1.0 + 2.0 ** -24 + 2.0 ** -52, 1.0 + 3 * 2.0 ** -24,   # ties to even, just past
          16777217.0, 16777219.0, 2.0 ** -126, 2.0 ** -126 * (1 - 2.0 ** -30)]
    rs = np.random.default_rng(1)
    xs += rs.normal(0, 1, 3000).tolist() + (rs.normal(0, 1, 3000) * 10.0 ** rs.integers(-45, 39, 3000)).tolist()
    got = np.array([R.f32(x) for x in xs])
    want = np.array([f32(x) for x in xs])
    assert same_bits(got, want), [(x, a, b) for x, a, b in zip(xs, got, want) if not same_bits(a, b)][:5]
    assert math.isnan(R.f32(math.nan)) and math.isnan(f32(math.nan))


def test_uniform_overflowing_float32_is_infinite_in_both():
    for lo, hi in [(-3.4e38, 3.4e38), (3.4e38, -3.4e38)]:
        a = PCG32(3).uniform(lo, hi)
        b = R.uniform(R.new(3), lo, hi)
        assert same_bits(a, b) and (math.isinf(a) or abs(a) <= 3.4028234663852886e38)
    assert math.isinf(R.uniform(R.new(3), 0.0, 1e300))


# --- the big sweep -----------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("seed", [3, 4, 5, 6, 7, 2 ** 64 - 1])
def test_millions_of_draws(seed):
    for kind in (UINT, SINGLE, BOOL, DIRECTION):
        check_kind(seed, kind, 1_000_000)
    check_kind(seed, UNIFORM, 500_000, -11.5, 11.5)
    check_kind(seed, PICK, 500_000, 144)
    for n in BOUNDS:
        check_kind(seed, INT, 100_000, n)
