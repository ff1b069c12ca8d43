"""The compiler against tests/oracle.py (a slow direct interpreter of
docs/dsl.md) on random well-typed programs in random toy scenes."""
import copy
import math

from hypothesis import given, settings
from hypothesis import strategies as st

from dsl import PASS, Type, check, compile_expr, to_text
from tests import oracle
from tests.programs import program_env, random_program
from tests.scenes import random_scene


def same(x, y) -> bool:
    if isinstance(x, tuple) or isinstance(y, tuple):
        return (isinstance(x, tuple) and isinstance(y, tuple) and len(x) == len(y)
                and all(same(p, q) for p, q in zip(x, y)))
    if isinstance(x, float) or isinstance(y, float):
        x, y = float(x), float(y)
        if math.isnan(x) or math.isnan(y):
            return math.isnan(x) and math.isnan(y)
        return x == y or abs(x - y) <= 1e-9 * max(1.0, abs(x))
    return x == y


def _compare(pseed, sseed, t, effects=False, depth=4, walls=True):
    env = program_env(effects=effects)
    node = random_program(pseed, t, env, max_depth=depth)
    assert check(node, env, t if t is not Type.VOID else None) in (t, Type.VOID)
    fn = compile_expr(node, env)
    rt, me = random_scene(sseed, walls=walls)
    rt2 = copy.deepcopy(rt)
    got = fn(rt, me)
    want = oracle.run(node, env, rt2, me)
    if t is Type.ACTION and want is None:
        want = PASS
    if t is Type.VOID:
        got = want = None
    assert same(got, want), f"{to_text(node)}\n compiled {got}\n oracle   {want}\n{fn.source}"
    assert same(rt.score, rt2.score)
    a, b = rt.objs[me].storage, rt2.objs[me].storage
    assert a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    assert (rt.surface_grid == rt2.surface_grid).all()
    assert rt.rng.random() == rt2.rng.random()          # the same draws, in order
    return node


SEEDS = st.integers(0, 2**31 - 1)


@settings(max_examples=400, deadline=None)
@given(SEEDS, SEEDS)
def test_actions_match_oracle(pseed, sseed):
    _compare(pseed, sseed, Type.ACTION, depth=5)


@settings(max_examples=150, deadline=None)
@given(SEEDS, SEEDS, st.sampled_from([Type.FLOAT, Type.VECTOR, Type.BOOL, Type.OBJECT]))
def test_values_match_oracle(pseed, sseed, t):
    _compare(pseed, sseed, t, depth=4)


@settings(max_examples=100, deadline=None)
@given(SEEDS, SEEDS)
def test_statements_match_oracle(pseed, sseed):
    _compare(pseed, sseed, Type.VOID, effects=True, depth=4, walls=False)


def test_fixed_seeds_cover_maxdirection():
    """Enough of the deterministic sample vectorises a maxDirection."""
    vec = 0
    for seed in range(200):
        node = _compare(seed, seed + 1, Type.ACTION, depth=5)
        env = program_env()
        if "_maxdir_vec" in compile_expr(node, env).source:
            vec += 1
    assert vec >= 20


PINNED = [
    # exactly opposite vectors: 1 + dot rounds to 0, not below (alignment is 0, not NaN)
    ("(alignment (maxDirection (* (raydist (maxDirection (* 0.0001 (raydist #1)))) (raydist #0))) "
     "(left (left (maxDirection (* (rundist (from none) Mouse) (raydist #0))))))", 89380317),
    # rundist's template depends on maxDirection's direction: the scalar loop
    ("(turn (maxDirection (rundist #0 (getTemplate (closest (closest cheese Cheese allVisible) "
     "(aligned #0 v) allVisible)))))", 1287969250),
]


def test_pinned_cases():
    from dsl import parse
    env = program_env()
    for text, sseed in PINNED:
        node = parse(text)
        t = check(node, env)
        rt, me = random_scene(sseed)
        rt2 = copy.deepcopy(rt)
        got = compile_expr(node, env)(rt, me)
        want = oracle.run(node, env, rt2, me)
        assert same(got, want), (text, got, want)
        assert t in (Type.FLOAT, Type.ACTION)


def test_compile_cache_and_deep_trees():
    import pytest

    from dsl import DslError, Env, Node, parse
    env = program_env()
    node = parse("(go (maxDirection (raydist #0)))")
    assert compile_expr(node, env) is compile_expr(parse(to_text(node)), env)
    assert compile_expr(node, env) is not compile_expr(node, Env(names=dict(env.names),
                                                                   templates=env.templates, tiles=False))
    deep = Node("dir", (Node("self"),))
    for _ in range(400):
        deep = Node("left", (deep,))
    with pytest.raises(DslError, match="too deep"):
        compile_expr(Node("go", (deep,)), env)
