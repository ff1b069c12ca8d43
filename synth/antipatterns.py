"""The antipatterns of the search, as data.

Every rule the original hard-codes in `Expression.IsGood` (ExpressionIsGood.cs)
is one named entry here, in the original's order, with a one-line reason and
`origin="original"`; the project's own extras follow with `origin="ours"`.
The game's own `patterns` (any subexpression structurally equal to one is
dropped) are applied by the matcher (`synth.matcher`) before these.

An entry applies to the operators named in `ops` (or, for the two general
rules, to every entry `applies` accepts) and rejects the node being built
when `test(store, children, free)` is true. Because enumeration is bottom-up
every subexpression was checked when it was built, so a rule only looks at
the root and its children. Tests read the store's arrays: `st.key[i]` is the
operator of node i (sensors are "$name", templates "%name"), `st.ch[i]` its
children, `st.free[i]` whether it mentions #0 outside a binder; children are
global ids in creation order, so `a < b` is the original's canonical order of
two subexpressions and `a == b` structural equality (the store never builds a
tree twice).

`switchable=False` marks the one scoping rule (an action with a free #0 is no
program); every other entry can be switched off by name (`SearchConfig.disabled`),
and every "ours" entry at once (`SearchConfig.ours=False`). docs/search.md lists
them all; tests/test_synth_antipatterns.py shows for each what it removes and
what it keeps.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

ORIGINAL, OURS = "original", "ours"
ORIGINS = (ORIGINAL, OURS)
LR = ("left", "right")


@dataclass(frozen=True)
class Antipattern:
    name: str
    reason: str
    origin: str
    test: Callable                    # (store, children, free) -> True: reject
    ops: tuple[str, ...] = ()         # the operators it applies to
    applies: Callable | None = None   # or: (grammar entry, grammar) -> whether it applies
    switchable: bool = True

    def __post_init__(self):
        if self.origin not in ORIGINS:
            raise ValueError(f"antipattern {self.name}: origin must be one of {ORIGINS}")
        if not self.reason or "\n" in self.reason:
            raise ValueError(f"antipattern {self.name}: needs a one-line reason")
        if bool(self.ops) == (self.applies is not None):
            raise ValueError(f"antipattern {self.name}: give ops or applies, not both")

    def applies_to(self, entry, grammar) -> bool:
        if self.applies is not None:
            return bool(self.applies(entry, grammar))
        return entry.kind == "op" and entry.name in self.ops


def _o(name, ops, reason, test):
    return Antipattern(name, reason, ORIGINAL, test, tuple(ops.split()))


# --- helpers --------------------------------------------------------------------

def _is_eq_none(st, cond) -> bool:
    """cond is (== none X)."""
    return st.key[cond] == "==" and st.key[st.ch[cond][0]] == "none"


def _twin_ifs(st, ch) -> bool:
    """Both branches are ifs on the same condition."""
    k = st.key
    a, b = ch[1], ch[2]
    return k[a] == "if" and k[b] == "if" and st.ch[a][0] == st.ch[b][0]


def _either(st, ch, op) -> bool:
    k = st.key
    return k[ch[0]] == op or k[ch[1]] == op


def _turn_ok(st, a) -> bool:
    k, c = st.key, st.ch
    if k[a] == "dir":
        return k[c[a][0]] == "self"
    if k[a] in LR:
        d = c[a][0]
        return k[d] == "dir" and k[c[d][0]] == "self"
    return False


def _doubled_self(st, ch, op) -> bool:
    """(f x (op x)) or (f (op x) x)."""
    k, c = st.key, st.ch
    a, b = ch
    return (k[b] == op and c[b][0] == a) or (k[a] == op and c[a][0] == b)


ANTIPATTERNS: tuple[Antipattern, ...] = (
    # --- general ---------------------------------------------------------------
    Antipattern("free-var-action", "an action containing #0 outside maxDirection is no program",
                ORIGINAL, lambda st, ch, free: free, applies=lambda e, g: e.ret is g.goal,
                switchable=False),
    Antipattern("binder-needs-var", "the argument of maxDirection must mention #0 (else every direction ties)",
                ORIGINAL, lambda st, ch, free: not st.free[ch[0]], applies=lambda e, g: e.binds),
    # --- if -----------------------------------------------------------------------
    _o("if-condition", "if", "the condition may not be not, true or false (swap the branches, or drop the if)",
       lambda st, ch, f: st.key[ch[0]] in ("not", "false", "true")),
    _o("if-same-branches", "if", "(if B X X) is X",
       lambda st, ch, f: ch[1] == ch[2]),
    _o("if-branch-has-condition", "if",
       "neither branch may contain the condition (or a conjunct of an `and` condition)",
       lambda st, ch, f: st.contains_factor(ch[1], ch[0]) or st.contains_factor(ch[2], ch[0])),
    _o("if-nested-branch", "if", "a nested if's branch may not equal the other outer branch",
       lambda st, ch, f: ((st.key[ch[1]] == "if" and ch[2] in st.ch[ch[1]][1:])
                          or (st.key[ch[2]] == "if" and ch[1] in st.ch[ch[2]][1:]))),
    _o("if-nested-condition", "if", "a nested if may not test the outer condition again",
       lambda st, ch, f: ((st.key[ch[1]] == "if" and st.ch[ch[1]][0] == ch[0])
                          or (st.key[ch[2]] == "if" and st.ch[ch[2]][0] == ch[0]))),
    _o("if-both-turn", "if", "both branches may not be turn",
       lambda st, ch, f: st.key[ch[1]] == "turn" and st.key[ch[2]] == "turn"),
    _o("if-none-goto", "if", "(if (== none X) (goto X) _): going to none does nothing",
       lambda st, ch, f: (_is_eq_none(st, ch[0]) and st.key[ch[1]] == "goto"
                          and st.ch[ch[0]][1] == st.ch[ch[1]][0])),
    _o("if-none-then-uses", "if", "under (== none X) the then-branch may not mention X (it is none there)",
       lambda st, ch, f: _is_eq_none(st, ch[0]) and st.contains(ch[1], st.ch[ch[0]][1])),
    _o("if-twin-same-then", "if", "(if _ (if B A _) (if B A _)): both inner ifs give A when B holds",
       lambda st, ch, f: _twin_ifs(st, ch) and st.ch[ch[1]][1] == st.ch[ch[2]][1]),
    _o("if-twin-order", "if",
       "(if b (if c ..) (if c ..)) is (if c (if b ..) (if b ..)): keep the one whose outer condition is later",
       lambda st, ch, f: _twin_ifs(st, ch) and ch[0] <= st.ch[ch[1]][0]),
    # --- actions -------------------------------------------------------------------
    _o("go-to", "go", "(go (to X)): write (goto X)",
       lambda st, ch, f: st.key[ch[0]] == "to"),
    _o("goto-target", "goto", "goto may not aim at self, none or what is held (or a vector op, by the original's list)",
       lambda st, ch, f: st.key[ch[0]] in ("self", "none", "equipped", "to", "from", "dir", "left", "right")),
    _o("turn-target", "turn", "turn only toward (dir self) or (left|right (dir self))",
       lambda st, ch, f: not _turn_ok(st, ch[0])),
    # --- booleans ------------------------------------------------------------------
    _o("not-argument", "not", "no not of not, ==, <, true or false",
       lambda st, ch, f: st.key[ch[0]] in ("not", "==", "false", "true", "<")),
    _o("eq-order", "==", "== is symmetric: the first argument's id is below the second's",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("eq-self", "==", "neither side of == may be self",
       lambda st, ch, f: _either(st, ch, "self")),
    _o("eq-both-closest", "==", "not both sides of == closest",
       lambda st, ch, f: st.key[ch[0]] == "closest" and st.key[ch[1]] == "closest"),
    _o("less-order", "<", "the operands of < in id order (branch swapping covers the other order)",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("less-x2-x2", "<", "(< (x2 a) (x2 b)) is (< a b)",
       lambda st, ch, f: st.key[ch[0]] == "x2" and st.key[ch[1]] == "x2"),
    _o("less-x2-alignment", "<",
       "(< (x2 ..) (alignment ..)) is rejected; the original's mirror test repeats it, "
       "so (< (alignment ..) (x2 ..)) stays",
       lambda st, ch, f: st.key[ch[0]] == "x2" and st.key[ch[1]] == "alignment"),
    _o("less-distance-alignment", "<",
       "(< (distance ..) (alignment ..)) is rejected; the mirror test repeats it, "
       "so (< (alignment ..) (distance ..)) stays",
       lambda st, ch, f: st.key[ch[0]] == "distance" and st.key[ch[1]] == "alignment"),
    _o("less-constant-x2-distance", "<", "constant against (x2 (distance ..)), in either order",
       lambda st, ch, f: any(st.key[a] == "constant" and st.key[b] == "x2"
                             and st.key[st.ch[b][0]] == "distance"
                             for a, b in ((ch[0], ch[1]), (ch[1], ch[0])))),
    _o("less-square", "<", "no square operand of < (taste)",
       lambda st, ch, f: _either(st, ch, "square")),
    _o("less-gap", "<", "no gap operand of <",
       lambda st, ch, f: _either(st, ch, "gap")),
    _o("less-doubled-self", "<", "(< a (x2 a)) and (< (x2 a) a) depend only on a's sign",
       lambda st, ch, f: _doubled_self(st, ch, "x2")),
    _o("aligned-order", "aligned", "aligned is symmetric: operands in id order",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("aligned-rotated", "aligned", "no left or right operand of aligned",
       lambda st, ch, f: _either(st, ch, "left") or _either(st, ch, "right")),
    _o("aligned-difference", "aligned", "no - operand of aligned",
       lambda st, ch, f: _either(st, ch, "-")),
    _o("near-order", "near", "near is symmetric: operands in id order",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("near-none", "near", "nothing is near none",
       lambda st, ch, f: _either(st, ch, "none")),
    _o("near-equipped", "near", "no equipped operand of near",
       lambda st, ch, f: _either(st, ch, "equipped")),
    _o("sees-none", "sees", "no one sees none, and none sees nothing",
       lambda st, ch, f: _either(st, ch, "none")),
    _o("sees-same", "sees", "(sees X X)",
       lambda st, ch, f: ch[0] == ch[1]),
    # --- floats --------------------------------------------------------------------
    _o("mul-order", "*", "* is commutative: factors in id order",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("mul-needs-var", "*", "both factors must mention #0 (a product only ranks directions)",
       lambda st, ch, f: not (st.has(ch[0], "#0") and st.has(ch[1], "#0"))),
    _o("mul-square-self", "*", "(* x (square x)) or (* (square x) x)",
       lambda st, ch, f: _doubled_self(st, ch, "square")),
    _o("mul-x2-self", "*", "(* x (x2 x)) or (* (x2 x) x)",
       lambda st, ch, f: _doubled_self(st, ch, "x2")),
    _o("mul-assoc-right", "*", "a * right factor's first factor must come after the left factor in id order",
       lambda st, ch, f: st.key[ch[1]] == "*" and ch[0] >= st.ch[ch[1]][0]),
    _o("mul-assoc-left", "*", "products associate to the right: no * left factor",
       lambda st, ch, f: st.key[ch[0]] == "*"),
    _o("mul-x2", "*", "no x2 factor (strong, but just)",
       lambda st, ch, f: _either(st, ch, "x2")),
    _o("mul-constant", "*", "no constant factor",
       lambda st, ch, f: _either(st, ch, "constant")),
    _o("square-argument", "square", "square only of an alignment (very rigid)",
       lambda st, ch, f: st.key[ch[0]] != "alignment"),
    _o("distance-order", "distance", "distance is symmetric: operands in id order",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("distance-none", "distance", "no distance to none",
       lambda st, ch, f: _either(st, ch, "none")),
    _o("distance-nested", "distance", "no distance operand of distance",
       lambda st, ch, f: _either(st, ch, "distance")),
    _o("alignment-order", "alignment", "alignment is symmetric: operands in id order",
       lambda st, ch, f: ch[0] >= ch[1]),
    _o("alignment-var", "alignment", "one operand of alignment must be #0 itself",
       lambda st, ch, f: st.key[ch[0]] != "#0" and st.key[ch[1]] != "#0"),
    _o("alignment-contains", "alignment", "neither operand of alignment may contain the other",
       lambda st, ch, f: st.contains(ch[0], ch[1]) or st.contains(ch[1], ch[0])),
    _o("gap-var", "gap", "gap's vector must mention #0: gap only ranks directions",
       lambda st, ch, f: not st.free[ch[0]]),
    _o("ray-maxdirection", "raydist rundist gap", "no maxDirection inside a ray's vector",
       lambda st, ch, f: st.has(ch[0], "maxDirection")),
    _o("ray-difference", "raydist rundist gap", "a ray's vector may not be a - (widening)",
       lambda st, ch, f: st.key[ch[0]] == "-"),
    _o("x2-argument", "x2", "no x2 of x2, square, alignment or gap",
       lambda st, ch, f: st.key[ch[0]] in ("x2", "square", "alignment", "gap")),
    # --- vectors -------------------------------------------------------------------
    _o("rotate-argument", "left right",
       "no left/right of randomDirection, left, right, from, averageDirection or #0",
       lambda st, ch, f: st.key[ch[0]] in ("randomDirection", "left", "right", "from",
                                             "averageDirection", "#0")),
    _o("right-of-difference", "right", "(right (- a b)) is (left (- b a))",
       lambda st, ch, f: st.key[ch[0]] == "-"),
    _o("rotate-rotated-difference", "left right", "no left/right of a - whose first operand is left/right",
       lambda st, ch, f: st.key[ch[0]] == "-" and st.key[st.ch[ch[0]][0]] in LR),
    _o("dir-argument", "dir", "no dir of none or of what is held",
       lambda st, ch, f: st.key[ch[0]] in ("none", "equipped")),
    _o("offset-argument", "to from", "no to/from of self, none or what is held",
       lambda st, ch, f: st.key[ch[0]] in ("self", "none", "equipped")),
    _o("maxdirection-needs-ray", "maxDirection", "the body of maxDirection must cast a ray: raydist, gap or rundist",
       lambda st, ch, f: not (st.has(ch[0], "raydist") or st.has(ch[0], "gap") or st.has(ch[0], "rundist"))),
    _o("maxdirection-root", "maxDirection", "the body of maxDirection may not be an alignment, square or x2",
       lambda st, ch, f: st.key[ch[0]] in ("alignment", "square", "x2")),
    _o("maxdirection-nested", "maxDirection", "no maxDirection inside maxDirection",
       lambda st, ch, f: st.has(ch[0], "maxDirection")),
    _o("minus-same", "-", "(- V V) is zero",
       lambda st, ch, f: ch[0] == ch[1]),
    _o("minus-nested", "-", "no + or - operand of -",
       lambda st, ch, f: st.key[ch[0]] in ("+", "-") or st.key[ch[1]] in ("+", "-")),
    _o("minus-from-first", "-", "the first operand of - may not be from",
       lambda st, ch, f: st.key[ch[0]] == "from"),
    _o("minus-rotated-self", "-", "(- y (left y)) and (- (left y) y): a strange transformation",
       lambda st, ch, f: ((st.key[ch[1]] in LR and st.ch[ch[1]][0] == ch[0])
                          or (st.key[ch[0]] in LR and st.ch[ch[0]][0] == ch[1]))),
    _o("minus-rotated-second", "-", "the second operand of - may not be left or right",
       lambda st, ch, f: st.key[ch[1]] in LR),
    _o("minus-random", "-", "no randomDirection operand of -",
       lambda st, ch, f: _either(st, ch, "randomDirection")),
    _o("minus-right-right", "-", "(- (right a) (right b)) is (right (- a b))",
       lambda st, ch, f: st.key[ch[0]] == "right" and st.key[ch[1]] == "right"),
    _o("minus-to-from", "-", "(- (to X) (from X)) and (- (from X) (to X)): twice one offset",
       lambda st, ch, f: (tuple(sorted((st.key[ch[0]], st.key[ch[1]]))) == ("from", "to")
                          and st.ch[ch[0]][0] == st.ch[ch[1]][0])),
    _o("minus-rotated-difference", "-", "the first operand of - may not be left/right of a -",
       lambda st, ch, f: st.key[ch[0]] in LR and st.key[st.ch[ch[0]][0]] == "-"),
    # --- ours ----------------------------------------------------------------------
    Antipattern("dead-free-var",
                "a node with #0 free whose type can never reach maxDirection's argument is in no program",
                OURS, lambda st, ch, free: free,
                applies=lambda e, g: e.ret is not g.goal and e.ret not in g.lambda_types()),
)

NAMES = tuple(p.name for p in ANTIPATTERNS)
OURS_NAMES = tuple(p.name for p in ANTIPATTERNS if p.origin == OURS)


def by_name(name: str) -> Antipattern:
    for p in ANTIPATTERNS:
        if p.name == name:
            return p
    raise KeyError(f"unknown antipattern '{name}'; known: {', '.join(NAMES)}")


__all__ = ["ANTIPATTERNS", "Antipattern", "NAMES", "ORIGINAL", "OURS", "OURS_NAMES", "by_name"]
