"""The bottom-up enumerator: closed-form counts on the paper's toy grammar,
agreement with an independent top-down generator on the DSL, well-typedness,
the size bound, and an order that does not depend on the process."""
import os
import subprocess
import sys
from pathlib import Path
from itertools import product
from math import comb

import pytest

from dsl import Signature, typecheck
from dsl.grammar import LAMBDA_VAR, Rule
from dsl.syntax import Node, parse, to_text
from dsl.types import Type
from synth.antipatterns import ANTIPATTERNS
from synth.enumerate import Enumerator, Grammar, compositions, count_expressions
from synth.patterns import AntipatternSet, Schema

E = Type.ACTION
TOY = Grammar((Rule("x", E), Rule("f", E, (E, E))))


def catalan(k):
    return comb(2 * k, k) // (k + 1)


def depth(node):
    return 1 + max((depth(a) for a in node.args), default=0)


def test_toy_grammar_counts_are_catalan_by_size():
    enum = Enumerator(TOY)
    by_size = {}
    for node in enum.candidates(15):
        by_size[node.size] = by_size.get(node.size, 0) + 1
    for n in range(1, 16):
        want = catalan((n - 1) // 2) if n % 2 else 0
        assert by_size.get(n, 0) == want, n
    assert count_expressions(TOY, 15)[(E, False)][1:] == [by_size.get(n, 0) for n in range(1, 16)]


def test_toy_grammar_depth_counts_follow_the_papers_recurrence():
    # N(d) = 1 + N(d-1)^2: trees of depth <= d have at most 2^d - 1 nodes
    nodes = list(Enumerator(TOY).candidates(15))
    n_prev = 0
    for d in range(1, 5):
        want = 1 + n_prev ** 2
        assert sum(1 for t in nodes if depth(t) <= d) == want
        n_prev = want


def test_toy_antipattern_makes_the_count_linear():
    # the paper: with f(., f(., .)) excluded, N(d) = d (left combs only)
    ap = AntipatternSet([Schema("no-right-nesting", "design", "f(., f(., .))",
                                texts=("(f _ (f _ _))",))])
    nodes = list(Enumerator(TOY, ap).candidates(15))
    for d in range(1, 9):
        assert sum(1 for t in nodes if depth(t) <= d) == d
    assert [t.size for t in nodes] == [1, 3, 5, 7, 9, 11, 13, 15]
    assert ap.counts["no-right-nesting"] > 0


def test_compositions():
    assert list(compositions(4, 2)) == [(1, 3), (2, 2), (3, 1)]
    assert list(compositions(2, 3)) == []
    assert len(list(compositions(7, 3))) == comb(6, 2)


# --- the DSL ------------------------------------------------------------------------

SIG = Signature.from_strings({"goal": "object", "hot": "bool", "power": "float", "wind": "vector"},
                             templates=["cheese"], features=["tiles", "equipment"])


def top_down(sig, t, n, in_lambda):
    """Every expression of type t and size exactly n, generated the other way
    round (from the root down), straight from the grammar table."""
    out = []
    if n == 1:
        for r in sig.rules():
            if not r.args and r.ret is t and (r.name != LAMBDA_VAR or in_lambda):
                out.append(Node(r.name))
        out += [Node(s) for s, st in sig.sensors.items() if st is t]
        if t is Type.TEMPLATE:
            out += [Node(name) for name in sig.templates]
        return out
    for r in sig.rules():
        if r.ret is not t or not r.args:
            continue
        for parts in compositions(n - 1, r.arity):
            kids = [top_down(sig, at, s, in_lambda or r.binds) for at, s in zip(r.args, parts)]
            out += [Node(r.name, tuple(args)) for args in product(*kids)]
    return out


def test_enumeration_without_antipatterns_is_every_well_typed_program():
    enum = Enumerator(Grammar.of(SIG))
    got = list(enum.candidates(5))
    want = [p for n in range(1, 6) for p in top_down(SIG, Type.ACTION, n, False)]
    assert len(got) == len(set(got)) == len(want)
    assert set(got) == set(want)
    for p in got:
        typecheck(p, SIG)


def test_counting_matches_building():
    g = Grammar.of(SIG)
    enum = Enumerator(g).build(6)
    counts = count_expressions(g, 6)
    for (t, is_open), per_size in counts.items():
        for n in range(1, 7):
            assert enum.count(t, n, is_open) == per_size[n], (t, is_open, n)


def free_lambda(node, bound=False):
    if node.op == LAMBDA_VAR:
        return not bound
    binds = node.op == "maxDirection"
    return any(free_lambda(a, bound or binds) for a in node.args)


def test_pruned_enumeration_is_well_typed_and_places_templates_and_lambda_right():
    ap = AntipatternSet(ANTIPATTERNS, facts={"has_use": True})
    enum = Enumerator(Grammar.of(SIG), ap)
    got = list(enum.candidates(7))
    assert len(got) == len(set(got))
    for p in got:
        typecheck(p, SIG)
        assert not free_lambda(p), to_text(p)
        for n in p.walk():
            for k, a in enumerate(n.args):
                if a.op in SIG.templates:
                    assert n.op == "rundist" and k == 1
    assert any(n.op == "rundist" for p in got for n in p.walk())
    assert ap.pruned > 0


def test_bigger_sizes_reuse_smaller_ones():
    # each size is combined from the banks below it: children are the very
    # objects already in the bank, never rebuilt
    enum = Enumerator(Grammar.of(SIG), AntipatternSet(ANTIPATTERNS)).build(6)
    ids = {id(n) for lists in enum.bank.values() for lst in lists for n in lst}
    for lists in enum.bank.values():
        for lst in lists:
            for n in lst:
                assert all(id(a) in ids for a in n.args if a.op not in SIG.templates)


def test_size_bound_yields_the_same_candidates_as_a_full_build():
    enum = Enumerator(Grammar.of(SIG), AntipatternSet(ANTIPATTERNS))
    bounded = list(enum.candidates(7))
    full = Enumerator(Grammar.of(SIG), AntipatternSet(ANTIPATTERNS)).build(7)
    want = [a for n in range(1, 8) for a in full.bank[(Type.ACTION, False)][n]]
    assert bounded == want
    # the bound saves building what cannot fit in an action of size 7
    assert full.count(Type.FLOAT, 7) > 0 and enum.count(Type.FLOAT, 7) == 0
    assert enum.count(Type.FLOAT, 5) == full.count(Type.FLOAT, 5)


def test_an_enumerator_resumes_only_with_its_bound():
    enum = Enumerator(TOY)
    list(enum.candidates(5))
    with pytest.raises(ValueError):
        list(enum.candidates(7))


ORDER_SCRIPT = """
from beyond_grid.registry import load_game_spec
from synth.antipatterns import ANTIPATTERNS
from synth.enumerate import Enumerator, Grammar
from synth.patterns import AntipatternSet
from dsl.syntax import to_text
spec = load_game_spec("ButtonCheese")
ap = AntipatternSet(ANTIPATTERNS, facts={"has_use": spec.has_use})
for n in Enumerator(Grammar.of(spec.signature()), ap).candidates(7):
    print(to_text(n))
"""


def test_order_is_the_same_in_every_process():
    # string hashes differ between processes; the order must not
    root = Path(__file__).resolve().parents[1]
    outs = [subprocess.run([sys.executable, "-c", ORDER_SCRIPT], capture_output=True, text=True, cwd=root,
                           env={**os.environ, "PYTHONHASHSEED": str(seed)}, check=True).stdout
            for seed in (1, 2)]
    assert outs[0] == outs[1]
    assert len(outs[0].splitlines()) > 300
    assert parse(outs[0].splitlines()[0]).size == 1
