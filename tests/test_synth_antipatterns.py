"""Every antipattern: an expression it removes and a neighbour it keeps; for
the exact ones, the removed expression computes the same as a kept spelling
(checked with the direct interpreter on random worlds). Then the set: counts,
switching patterns off, context-sensitive ones, and the enumeration it gives."""
import math

import numpy as np
import pytest

from dsl import Signature, typecheck
from dsl.errors import DslError
from dsl.syntax import Node, parse, to_text
from dsl.toyworld import ToyPerception, ToyWorld
from synth.antipatterns import ANTIPATTERNS, NAMES, by_name
from synth.enumerate import Enumerator, Grammar
from synth.patterns import EXACT, AntipatternSet, Predicate, Schema
from tests.oracle import evaluate
from tests.scenes import random_bodies

SIG = Signature.from_strings({"goal": "object", "cat": "object", "hot": "bool", "power": "float",
                              "wind": "vector"}, templates=["cheese"], features=["tiles", "equipment"])

# name: (removed, kept, same). `same`: for exact ones, an expression the
# removed one equals (or a pair (a, b) of equal expressions that shows it in
# context); None where the claim rests on engine semantics or is a design choice.
EXAMPLES = {
    "double-negation": ("(not (not hot))", "(not hot)", "hot"),
    "negated-guard": ("(if (not hot) use (goto goal))", "(if hot use (goto goal))",
                      "(if hot (goto goal) use)"),
    "compare-with-itself": ("(< power power)", "(< power 2.5)", "(< 2.5 2.5)"),
    "equal-to-itself": ("(== goal goal)", "(== goal none)", "(== none none)"),
    "aligned-with-itself": ("(aligned wind wind)", "(aligned wind (to goal))", "(== none none)"),
    "self-is-not-none": ("(== self none)", "(== goal none)", "(< 2.5 2.5)"),
    "self-is-no-sensor": ("(== self goal)", "(== goal none)", None),
    "constant-comparison": ("(< 2.5 (x2 2.5))", "(< 2.5 power)", "(== none none)"),
    "alignment-vs-constant": ("(< (alignment wind (to goal)) 2.5)", "(< (alignment wind (to goal)) power)",
                              "(== none none)"),
    "gap-beyond-raydist": ("(< (raydist wind) (gap wind))", "(< (gap wind) (raydist wind))", "(< 2.5 2.5)"),
    "rundist-below-raydist": ("(< (rundist wind cheese) (raydist wind))",
                              "(< (raydist wind) (rundist wind cheese))", "(< 2.5 2.5)"),
    "compare-doubled": ("(< (x2 power) (x2 2.5))", "(< (x2 power) 2.5)", "(< power 2.5)"),
    "commutative-order": ("(* power 2.5)", "(* 2.5 power)", "(* 2.5 power)"),
    "same-branches": ("(if hot use use)", "(if hot use (goto goal))", "use"),
    "guard-retest": ("(if hot (if hot use (goto goal)) (goto none))",
                     "(if hot (if (< power 2.5) use (goto goal)) (goto none))", "(if hot use (goto none))"),
    "known-comparison": ("(if (< power 2.5) (if (< 2.5 power) use (goto goal)) (goto none))",
                         "(if (< power 2.5) (goto none) (if (< 2.5 power) use (goto goal)))",
                         "(if (< power 2.5) (goto goal) (goto none))"),
    "equal-objects-in-branch": ("(if (== cat goal) (goto goal) use)", "(if (== cat goal) use (goto goal))",
                                "(if (== cat goal) (goto cat) use)"),
    "goto-self": ("(goto self)", "(goto goal)", "(go (dir self))"),
    "use-does-nothing": ("use", "(goto goal)", None),
    "vector-to-self": ("(to self)", "(to goal)", "(- (to goal) (to goal))"),
    "vector-of-none": ("(dir none)", "(dir goal)", "(- (to goal) (to goal))"),
    "undo-rotation": ("(left (right wind))", "(left (left wind))", "wind"),
    "half-turn-right": ("(right (right wind))", "(right wind)", "(left (left wind))"),
    "three-quarter-turn": ("(left (left (left wind)))", "(left (left wind))", "(right wind)"),
    "reversed-offset": ("(left (left (to goal)))", "(left (to goal))", "(from goal)"),
    "rotated-from": ("(left (from goal))", "(left (to goal))", "(right (to goal))"),
    "difference-with-itself": ("(- wind wind)", "(- wind (to goal))", "(to self)"),
    "rotated-difference": ("(- (left wind) (left (to goal)))", "(- (left wind) (to goal))",
                           "(left (- wind (to goal)))"),
    "difference-of-from": ("(- (from goal) (from cat))", "(- (to goal) (from cat))", "(- (to cat) (to goal))"),
    "redundant-difference": ("(- wind (- wind (to goal)))", "(- wind (- (to goal) wind))", "(to goal)"),
    "maxdirection-without-lambda": ("(maxDirection (raydist wind))", "(maxDirection (raydist #0))",
                                    "(dir self)"),
    "scaled-lambda-term": ("(x2 (raydist #0))", "(x2 (raydist wind))",
                           ("(maxDirection (* (gap #0) (x2 (raydist #0))))",
                            "(maxDirection (* (gap #0) (raydist #0)))")),
    "rotated-lambda": ("(maxDirection (raydist (left #0)))", "(maxDirection (raydist (- (left #0) #0)))", None),
    "maxdirection-alignment": ("(maxDirection (alignment #0 wind))",
                               "(maxDirection (* (raydist #0) (alignment #0 wind)))", None),
    "product-of-doubled": ("(* (x2 power) power)", "(x2 (* power power))", "(x2 (* power power))"),
    "product-association": ("(* (* power power) 2.5)", "(* 2.5 (* power power))", None),
    "self-alignment": ("(alignment wind wind)", "(alignment wind (to goal))", None),
    "self-distance": ("(distance goal goal)", "(distance self goal)", None),
    "distance-to-none": ("(distance goal none)", "(distance goal self)", None),
    "perpendicular": ("(alignment wind (left wind))", "(alignment wind (left (to goal)))", None),
    "rotate-both": ("(alignment (left wind) (left (to goal)))", "(alignment (left wind) (to goal))", None),
    "opposite-offsets": ("(aligned (to goal) (from goal))", "(aligned (to goal) (from cat))", None),
    "equipped-distance": ("(distance (equipped self) goal)", "(distance self goal)", None),
    "equipped-offset": ("(to (equipped goal))", "(to goal)", None),
    "equipped-of-equipped": ("(equipped (equipped self))", "(equipped self)", None),
    "equipped-none": ("(equipped none)", "(equipped goal)", "none"),
}
FACTS = {"use-does-nothing": {"has_use": False}}


def typed(text):
    """Parse and type-check an example (inside a maxDirection when it uses #0)."""
    node = parse(text)
    try:
        typecheck(node, SIG, expected=None)
    except DslError:
        for wrap in ("(maxDirection {})", "(maxDirection (raydist {}))"):
            try:
                typecheck(parse(wrap.format(text)), SIG, expected=None)
                return node
            except DslError:
                pass
        raise
    return node


def only(name, facts=None):
    return AntipatternSet([by_name(name)], facts=facts if facts is not None else FACTS.get(name, {}))


def test_every_antipattern_has_examples_and_there_are_dozens():
    assert set(EXAMPLES) == set(NAMES)
    assert len(NAMES) >= 36
    kinds = {p.kind for p in ANTIPATTERNS}
    assert kinds == {"exact", "design"}
    assert any(p.context for p in ANTIPATTERNS)


@pytest.mark.parametrize("name", NAMES)
def test_removes_its_example_and_keeps_the_neighbour(name):
    removed, kept, _same = EXAMPLES[name]
    aps = only(name)
    assert aps.which(typed(removed)) == [name]
    assert aps.which(typed(kept)) == []
    assert aps.check(typed(removed)) == name and aps.counts[name] == 1


# --- the exact ones are equivalences ---------------------------------------------------

def random_world(seed):
    rng = np.random.default_rng(seed)
    circles, boxes = random_bodies(rng, templates=1)
    wind = (0.0, 0.0) if rng.random() < 0.2 else (float(rng.normal()), float(rng.normal()))
    sensors = {"goal": 1, "cat": int(rng.integers(1, 3)) if rng.random() < 0.8 else None,
               "hot": bool(rng.random() < 0.5), "power": float(rng.choice([2.5, rng.uniform(0, 6)])),
               "wind": wind}
    return ToyWorld(circles, boxes, set(), ray_range=20.0), sensors


def same_value(a, b):
    if isinstance(a, tuple) and len(a) == 4:      # an action
        return a[2:] == b[2:] and a[0] == pytest.approx(b[0], abs=1e-9) and a[1] == pytest.approx(b[1], abs=1e-9)
    if isinstance(a, tuple):
        return a == pytest.approx(b, abs=1e-9)
    if isinstance(a, float):
        return a == pytest.approx(b, rel=1e-12, abs=1e-12)
    return a == b


EXACT_WITH_CHECK = [n for n in NAMES if by_name(n).kind == EXACT and EXAMPLES[n][2] is not None]


@pytest.mark.parametrize("name", EXACT_WITH_CHECK)
def test_exact_antipatterns_lose_nothing(name):
    removed, _kept, same = EXAMPLES[name]
    a, b = same if isinstance(same, tuple) else (removed, same)
    a, b = typed(a), typed(b)
    rng = np.random.default_rng(7)
    for seed in range(150):
        w, sensors = random_world(seed)
        lam = None
        if any(n.op == "#0" for n in a.walk()):
            t = rng.uniform(0, 2 * math.pi)
            lam = (math.cos(t), math.sin(t))
        va = evaluate(a, ToyPerception(w, 0, sensors), SIG, lam)
        vb = evaluate(b, ToyPerception(w, 0, sensors), SIG, lam)
        assert same_value(va, vb), (seed, to_text(a), va, to_text(b), vb)


def test_exact_antipatterns_not_checked_semantically_are_the_engine_ones():
    unchecked = {n for n in NAMES if by_name(n).kind == EXACT and EXAMPLES[n][2] is None}
    assert unchecked == {"self-is-no-sensor", "use-does-nothing"}


# --- the set ------------------------------------------------------------------------------

def test_use_antipattern_depends_on_the_game():
    assert only("use-does-nothing", {"has_use": False}).which(Node("use")) == ["use-does-nothing"]
    assert only("use-does-nothing", {"has_use": True}).which(Node("use")) == []


def test_context_sensitive_guard_is_found_at_any_depth():
    aps = only("guard-retest")
    deep = typed("(if hot (if (< power 2.5) use (if (aligned wind (to goal)) (goto cat) (if hot use (goto goal)))) "
                 "(goto none))")
    assert aps.which(deep) == ["guard-retest"]
    other = typed("(if (< power 2.5) (if (aligned wind (to goal)) (goto cat) (if hot use (goto goal))) (goto none))")
    assert aps.which(other) == []


def test_switching_off_lets_an_expression_through():
    def cands(disabled):
        ap = AntipatternSet(ANTIPATTERNS, disabled=disabled)
        return {to_text(n) for n in Enumerator(Grammar.of(SIG), ap).candidates(4)}, ap
    on, ap_on = cands(())
    off, ap_off = cands(("vector-to-self",))
    assert "(go (to self))" in off and "(go (to self))" not in on
    assert ap_on.counts["vector-to-self"] == 2 and ap_off.counts["vector-to-self"] == 0
    assert on < off


def test_counts_account_for_everything_removed():
    ap = AntipatternSet(ANTIPATTERNS)
    enum = Enumerator(Grammar.of(SIG), ap).build(6)
    assert ap.pruned == enum.considered - sum(enum.built) > 0
    assert ap.counts["commutative-order"] > 0


def test_nothing_kept_contains_a_removed_subexpression():
    ap = AntipatternSet(ANTIPATTERNS)
    enum = Enumerator(Grammar.of(SIG), ap).build(6)
    for lists in enum.bank.values():
        for lst in lists:
            for node in lst:
                for sub in node.walk():
                    assert not ap.which(sub), (to_text(node), to_text(sub))


def test_bad_definitions_are_refused():
    with pytest.raises(ValueError):
        Schema("x", "maybe", "a reason", texts=("(not _)",))
    with pytest.raises(ValueError):
        Schema("x", "exact", "two\nlines", texts=("(not _)",))
    with pytest.raises(ValueError):
        Schema("x", "exact", "root is a variable", texts=("?A",))
    with pytest.raises(ValueError):
        Predicate("x", "exact", "no ops", test=lambda n: True)
    with pytest.raises(ValueError):
        AntipatternSet([by_name("goto-self"), by_name("goto-self")])
    with pytest.raises(KeyError):
        AntipatternSet(ANTIPATTERNS, disabled=("no-such-pattern",))


def test_schema_variables_must_agree():
    ap = AntipatternSet([Schema("same-sides", "exact", "test", texts=("(- ?A ?A)",))])
    assert ap.which(parse("(- wind wind)")) == ["same-sides"]
    assert ap.which(parse("(- wind (to goal))")) == []
