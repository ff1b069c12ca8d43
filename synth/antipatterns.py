"""The antipatterns of the search, as data (paper section 5.1).

Each entry is a named pattern with a one-line reason and a kind: `exact` (the
removed expression is equivalent to a kept, usually smaller, one: nothing is
lost) or `design` (a deliberate trade of a little expressivity for a smaller
space, like the paper's `(distance (equipped A) B)`). `docs/search.md` lists
them with what each prunes; `tests/test_synth_antipatterns.py` shows, for
every one, an expression it removes and a neighbour it keeps.

"Is the zero vector" below means: a vector that stands for the facing where a
direction is read (docs/dsl.md) and adds nothing in a difference, so every
use of it has a spelling without it.
"""
from __future__ import annotations

from dsl.grammar import BY_NAME, LAMBDA_VAR
from synth.patterns import (BINDERS, DESIGN, EXACT, GuardRetest, KnownComparison, Predicate,
                            Schema, const_value, mentions_lambda, node_lt)

SYMMETRIC = frozenset({"*", "==", "aligned", "alignment", "distance"})


def _is_sensor_leaf(node) -> bool:
    # templates only stand as rundist's 2nd argument, so a leaf that is no
    # construct of the grammar, inside `==`, is an object sensor
    return not node.args and node.op not in BY_NAME


def _self_vs_sensor(node) -> bool:
    a, b = node.args
    return (a.op == "self" and _is_sensor_leaf(b)) or (b.op == "self" and _is_sensor_leaf(a))


def _both_constant(node) -> bool:
    return const_value(node.args[0]) is not None and const_value(node.args[1]) is not None


def _alignment_vs_constant(node) -> bool:
    for a, c in (node.args, node.args[::-1]):
        if a.op == "alignment":
            v = const_value(c)
            if v is not None and abs(v) > 1.0:
                return True
    return False


def _out_of_order(node) -> bool:
    return node_lt(node.args[1], node.args[0])


def _no_lambda(node) -> bool:
    return not mentions_lambda(node.args[0])


def _scaled_lambda_term(node) -> bool:
    # an open float only ever feeds `*` and, in the end, maxDirection's argmax
    # (no construct turns a float inside a lambda into anything else), and a
    # positive factor moves no argmax
    if not mentions_lambda(node):
        return False
    if node.op == "x2":
        return True
    return any((v := const_value(a)) is not None and v > 0 for a in node.args)


def _lambda_occurrences(node, parent, out):
    if node.op == LAMBDA_VAR:
        out.append(parent)
    elif node.op not in BINDERS:
        for a in node.args:
            _lambda_occurrences(a, node.op, out)


def _rotated_lambda(node) -> bool:
    parents: list = []
    _lambda_occurrences(node.args[0], "maxDirection", parents)
    return bool(parents) and parents[0] in ("left", "right") and all(p == parents[0] for p in parents)


def _mentions(node, sub) -> bool:
    return node == sub or any(_mentions(a, sub) for a in node.args)


def _equal_objects_in_branch(node) -> bool:
    guard = node.args[0]
    if guard.op != "==":
        return False
    a, b = guard.args
    larger = a if node_lt(b, a) else b
    return _mentions(node.args[1], larger)


ANTIPATTERNS = (
    # --- booleans -------------------------------------------------------------------
    Schema("double-negation", EXACT, "(not (not B)) is B",
           texts=("(not (not ?A))",)),
    Schema("negated-guard", EXACT, "(if (not B) X Y) is (if B Y X)",
           texts=("(if (not _) _ _)",)),
    Schema("compare-with-itself", EXACT, "(< A A) is always false",
           texts=("(< ?A ?A)",)),
    Schema("equal-to-itself", EXACT, "(== O O) is always true",
           texts=("(== ?A ?A)",)),
    Schema("aligned-with-itself", EXACT, "(aligned V V) is always true",
           texts=("(aligned ?A ?A)",)),
    Schema("self-is-not-none", EXACT, "(== self none) is always false",
           texts=("(== self none)", "(== none self)")),
    Predicate("self-is-no-sensor", EXACT,
              "an object sensor never reports the character itself, so (== self S) is false",
              ops=frozenset({"=="}), test=_self_vs_sensor),
    Predicate("constant-comparison", EXACT,
              "(< C D) of two constants has the same value in every frame",
              ops=frozenset({"<"}), test=_both_constant),
    Predicate("alignment-vs-constant", EXACT,
              "an alignment lies in [-1, 1] and every constant is at least 2.5: the comparison is constant",
              ops=frozenset({"<"}), test=_alignment_vs_constant),
    Schema("gap-beyond-raydist", EXACT,
           "(< (raydist V) (gap V)) is false: gap's three rays include raydist's ray",
           texts=("(< (raydist ?V) (gap ?V))",)),
    Schema("rundist-below-raydist", EXACT,
           "(< (rundist V T) (raydist V)) is false: rundist is raydist's distance or the ray range",
           texts=("(< (rundist ?V _) (raydist ?V))",)),
    Schema("compare-doubled", EXACT, "(< (x2 A) (x2 B)) is (< A B)",
           texts=("(< (x2 _) (x2 _))",)),
    Predicate("commutative-order", EXACT,
              "*, ==, aligned, alignment and distance are symmetric: keep one argument order",
              ops=SYMMETRIC, test=_out_of_order),
    # --- actions ---------------------------------------------------------------------
    Schema("same-branches", EXACT, "(if B X X) is X",
           texts=("(if _ ?A ?A)",)),
    GuardRetest("guard-retest", EXACT,
                "inside a branch guarded by B the value of B is known: no test of B again"),
    KnownComparison("known-comparison", EXACT,
                    "inside the branch where (< A B) holds, (< B A) is false"),
    Predicate("equal-objects-in-branch", EXACT,
              "where (== A B) holds A and B are one object: the branch names the smaller",
              ops=frozenset({"if"}), test=_equal_objects_in_branch, context=True),
    Schema("goto-self", EXACT, "(goto self) walks straight on, as (go (dir self)) does",
           texts=("(goto self)",)),
    Schema("use-does-nothing", EXACT,
           "in a game without an onUse trigger for the character, use moves as (go (dir self))",
           texts=("use",), when=lambda facts: facts.get("has_use") is False),
    # --- vectors --------------------------------------------------------------------
    Schema("vector-to-self", EXACT, "(to self) and (from self) are the zero vector",
           texts=("(to self)", "(from self)")),
    Schema("vector-of-none", EXACT, "(to none), (from none) and (dir none) are the zero vector",
           texts=("(to none)", "(from none)", "(dir none)")),
    Schema("undo-rotation", EXACT, "(left (right V)) and (right (left V)) are V",
           texts=("(left (right _))", "(right (left _))")),
    Schema("half-turn-right", EXACT, "(right (right V)) is (left (left V)): one spelling of -V",
           texts=("(right (right _))",)),
    Schema("three-quarter-turn", EXACT, "(left (left (left V))) is (right V)",
           texts=("(left (left (left _)))",)),
    Schema("reversed-offset", EXACT, "(left (left (to O))) is (from O), and the other way round",
           texts=("(left (left (to _)))", "(left (left (from _)))")),
    Schema("rotated-from", EXACT, "(left (from O)) is (right (to O)); (right (from O)) is (left (to O))",
           texts=("(left (from _))", "(right (from _))")),
    Schema("difference-with-itself", EXACT, "(- V V) is the zero vector",
           texts=("(- ?A ?A)",)),
    Schema("rotated-difference", EXACT, "(- (left U) (left V)) is (left (- U V)), a node smaller",
           texts=("(- (left _) (left _))", "(- (right _) (right _))")),
    Schema("difference-of-from", EXACT, "(- (from A) (from B)) is (- (to B) (to A))",
           texts=("(- (from _) (from _))",)),
    Schema("redundant-difference", EXACT, "(- U (- U V)) is V; (- (- U V) U) is (left (left V))",
           texts=("(- ?A (- ?A _))", "(- (- ?A _) ?A)")),
    Predicate("maxdirection-without-lambda", EXACT,
              "a maxDirection body without #0 ties everywhere: the result is the facing, (dir self)",
              ops=frozenset({"maxDirection"}), test=_no_lambda),
    Predicate("scaled-lambda-term", EXACT,
              "a #0 term scaled by a positive constant, (x2 F) or (* C F), moves no maxDirection maximum",
              ops=frozenset({"x2", "*"}), test=_scaled_lambda_term),
    Predicate("rotated-lambda", DESIGN,
              "a body that reads #0 only as (left #0) is the unrotated body's maximum turned (but for ties)",
              ops=frozenset({"maxDirection"}), test=_rotated_lambda),
    Schema("maxdirection-alignment", DESIGN,
           "the sampled direction best aligned with V is V to within 11.25 degrees: write V",
           texts=("(maxDirection (alignment #0 _))", "(maxDirection (alignment _ #0))")),
    # --- floats ---------------------------------------------------------------------
    Schema("product-of-doubled", EXACT, "(* (x2 A) B) is (x2 (* A B)): keep one spelling",
           texts=("(* (x2 _) _)", "(* _ (x2 _))")),
    Schema("product-association", DESIGN,
           "(* (* A B) C) is (* A (* B C)) up to rounding: keep one grouping",
           texts=("(* (* _ _) _)",)),
    Schema("self-alignment", DESIGN,
           "(alignment V V) is the constant 1; the language's constants are 2.5 and its doublings",
           texts=("(alignment ?A ?A)",)),
    Schema("self-distance", DESIGN, "(distance O O) is a constant: 0, or FAR for none",
           texts=("(distance ?A ?A)",)),
    Schema("distance-to-none", DESIGN, "(distance O none) is the constant FAR",
           texts=("(distance _ none)", "(distance none _)")),
    Schema("perpendicular", DESIGN,
           "V and (left V) are 90 degrees apart: alignment 0 and not aligned (unless V is zero)",
           texts=("(alignment ?A (left ?A))", "(alignment ?A (right ?A))",
                  "(aligned ?A (left ?A))", "(aligned ?A (right ?A))")),
    Schema("rotate-both", DESIGN,
           "turning both vectors by 90 degrees keeps the angle between them (unless one is zero)",
           texts=("(alignment (left _) (left _))", "(alignment (right _) (right _))",
                  "(aligned (left _) (left _))", "(aligned (right _) (right _))")),
    Schema("opposite-offsets", DESIGN,
           "(to O) and (from O) point opposite ways: alignment -1, not aligned (unless O is self or none)",
           texts=("(alignment (to ?O) (from ?O))", "(alignment (from ?O) (to ?O))",
                  "(aligned (to ?O) (from ?O))", "(aligned (from ?O) (to ?O))")),
    # --- objects and equipment -----------------------------------------------------------
    Schema("equipped-distance", DESIGN,
           "distances between base objects suffice, not to or from what they hold (the paper's example)",
           texts=("(distance (equipped _) _)", "(distance _ (equipped _))")),
    Schema("equipped-offset", DESIGN,
           "a held object rides its holder: (to (equipped O)) is (to O) whenever O holds one",
           texts=("(to (equipped _))", "(from (equipped _))", "(goto (equipped _))",
                  "(dir (equipped _))")),
    Schema("equipped-of-equipped", DESIGN, "a held object holds nothing",
           texts=("(equipped (equipped _))",)),
    Schema("equipped-none", EXACT, "(equipped none) is none",
           texts=("(equipped none)",)),
)

NAMES = tuple(p.name for p in ANTIPATTERNS)


def by_name(name: str):
    for p in ANTIPATTERNS:
        if p.name == name:
            return p
    raise KeyError(f"unknown antipattern '{name}'; known: {', '.join(NAMES)}")


__all__ = ["ANTIPATTERNS", "NAMES", "by_name"]
