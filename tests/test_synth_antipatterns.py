"""Every antipattern: what it removes and what it keeps (each rule alone, on
nodes built in a chosen id order), the list as data, switching rules off,
the game's patterns, and the effect in a real enumeration."""
import pytest

from dsl.syntax import Node, parse
from dsl.types import Type
from synth.antipatterns import ANTIPATTERNS, NAMES, ORIGINAL, OURS, OURS_NAMES, by_name
from synth.enumerate import Store
from synth.filter import CandidateFilter
from synth.grammar import OP, Entry, build_grammar, core_entries, function_entry
from synth.matcher import PATTERNS, Matcher

A, B, F, V, O, T, L = (Type.ACTION, Type.BOOL, Type.FLOAT, Type.VECTOR, Type.OBJECT, Type.TEMPLATE,
                       Type.LIST)


def wide_grammar(patterns=()):
    """Core (with use), the functions every rule mentions, two of each kind of sensor."""
    g = build_grammar(has_use=True,
                      functions=["raydist", "turn", "rundist", "gap", "aligned", "near", "sees", "not", "and",
                                 "closest", "all", "equipped", "randomDirection"],
                      sensors=[("cat", O), ("dog", O), ("n", B), ("m", B), ("w", V), ("p", F)],
                      templates=["Cat"], patterns=patterns)
    extra = (Entry("+", OP, V, (V, V)), Entry("averageDirection", OP, V, (F,), binds=True))
    return type(g)(g.entries + extra, g.goal, g.has_use, g.required, g.patterns)


G = wide_grammar()


class Built:
    """A store filled by hand: trees interned children first, in the order
    given (so ids, the canonical order, are chosen), with no rule applied."""

    def __init__(self, g=G, order=()):
        self.g = g
        self.st = Store(g, None)
        self.ids = {}
        for text in order:
            self.intern(parse(text))

    def _parts(self, node):
        ch = tuple(self.intern(a) for a in node.args)
        ei = self.g.index[self.g.key_of(node.op)]
        e = self.g.entries[ei]
        st = self.st
        free = node.op == "#0" or (not e.binds and any(st.free[c] for c in ch))
        mask = 1 << ei
        for c in ch:
            mask |= st.mask[c]
        for bag in st.bags.values():
            while len(bag) <= node.size:
                bag.append([])
        return ei, ch, free, mask

    def intern(self, node):
        if node not in self.ids:
            ei, ch, free, mask = self._parts(node)
            self.ids[node] = self.st._add(ei, ch, node.size, free, mask)
        return self.ids[node]

    def verdict(self, text, rules):
        node = text if isinstance(text, Node) else parse(text)
        ei, ch, free, _ = self._parts(node)
        return Matcher(self.g, antipatterns=rules).reject(self.st, ei, ch, free, node.size)


# rule: (removed, kept, order to intern first)
EXAMPLES = {
    "free-var-action": (["(go #0)", "(if n (go (raydist #0)) use)"], ["(go (maxDirection (raydist #0)))"], ()),
    "binder-needs-var": (["(maxDirection (raydist (dir self)))"], ["(maxDirection (raydist #0))"], ()),
    "if-condition": (["(if (not n) (goto cat) use)", "(if true (goto cat) use)", "(if false use (goto cat))"],
                     ["(if n (goto cat) use)"], ()),
    "if-same-branches": (["(if n (goto cat) (goto cat))"], ["(if n (goto cat) (goto dog))"], ()),
    "if-branch-has-condition": (["(if n (goto cat) (if n (goto dog) use))",
                                 "(if (== none cat) (if (== none cat) use (goto dog)) use)",
                                 "(if (and n m) (goto cat) (if m use (goto dog)))"],
                                ["(if n (goto cat) (if m (goto dog) use))", "(if (and n m) (goto cat) use)"], ()),
    "if-nested-branch": (["(if n (if m (goto cat) (goto dog)) (goto dog))",
                          "(if n use (if m use (goto dog)))"],
                         ["(if n (if m (goto cat) (goto dog)) use)"], ()),
    "if-nested-condition": (["(if n (if n (goto cat) (goto dog)) use)", "(if n use (if n (goto cat) use))"],
                            ["(if n (if m (goto cat) (goto dog)) use)"], ()),
    "if-both-turn": (["(if n (turn (dir self)) (turn (left (dir self))))"], ["(if n (turn (dir self)) (goto cat))"],
                     ()),
    "if-none-goto": (["(if (== none cat) (goto cat) use)"], ["(if (== none cat) (goto dog) use)"], ()),
    "if-none-then-uses": (["(if (== none cat) (go (to cat)) use)", "(if (== none cat) (goto cat) use)"],
                          ["(if (== none cat) use (go (to cat)))", "(if (== none dog) (go (to cat)) use)"], ()),
    "if-twin-same-then": (["(if n (if m (goto cat) use) (if m (goto cat) (goto dog)))"],
                          ["(if n (if m (goto cat) use) (if m (goto dog) use))"], ()),
    "if-twin-order": (["(if n (if m (goto cat) use) (if m (goto dog) use))"],
                      ["(if m (if n (goto cat) use) (if n (goto dog) use))"], ("n", "m")),
    "go-to": (["(go (to cat))"], ["(go (from cat))", "(go (left (to cat)))"], ()),
    "goto-target": (["(goto self)", "(goto none)", "(goto (equipped cat))"], ["(goto cat)"], ()),
    "turn-target": (["(turn (dir cat))", "(turn (to cat))", "(turn (left (dir cat)))"],
                    ["(turn (dir self))", "(turn (right (dir self)))", "(turn (left (dir self)))"], ()),
    "not-argument": (["(not (not n))", "(not (== cat dog))", "(not (< p constant))", "(not true)"],
                     ["(not n)", "(not (aligned w (to cat)))"], ()),
    "eq-order": (["(== dog cat)", "(== cat cat)"], ["(== cat dog)"], ("cat", "dog")),
    "eq-self": (["(== self cat)", "(== cat self)"], ["(== none cat)"], ()),
    "eq-both-closest": (["(== (closest self Cat all) (closest cat Cat all))"], ["(== cat (closest self Cat all))"],
                        ()),
    "less-order": (["(< p constant)", "(< p p)"], ["(< constant p)"], ("constant", "p")),
    "less-x2-x2": (["(< (x2 p) (x2 constant))"], ["(< p (x2 constant))"], ()),
    # the original's mirror test repeats the first: (< (alignment ..) (x2 ..)) stays (docs/search.md)
    "less-x2-alignment": (["(< (x2 p) (alignment #0 w))"], ["(< (alignment #0 w) (x2 p))"], ()),
    "less-distance-alignment": (["(< (distance self cat) (alignment #0 w))"],
                                ["(< (alignment #0 w) (distance self cat))"], ()),
    "less-constant-x2-distance": (["(< constant (x2 (distance self cat)))", "(< (x2 (distance self cat)) constant)"],
                                  ["(< constant (x2 p))", "(< constant (distance self cat))"], ()),
    "less-square": (["(< p (square (alignment #0 w)))", "(< (square p) p)"], ["(< p (alignment #0 w))"], ()),
    "less-gap": (["(< p (gap w))", "(< (gap w) p)"], ["(< p (raydist w))"], ()),
    "less-doubled-self": (["(< p (x2 p))", "(< (x2 p) p)"], ["(< constant (x2 p))"], ()),
    "aligned-order": (["(aligned (dir self) w)"], ["(aligned w (dir self))"], ("w", "(dir self)")),
    "aligned-rotated": (["(aligned w (left w))", "(aligned (right w) (to cat))"], ["(aligned w (to cat))"], ()),
    "aligned-difference": (["(aligned w (- w (to cat)))"], ["(aligned w (to cat))"], ()),
    "near-order": (["(near dog cat)"], ["(near cat dog)"], ("cat", "dog")),
    "near-none": (["(near none cat)", "(near cat none)"], ["(near self cat)"], ()),
    "near-equipped": (["(near cat (equipped dog))"], ["(near cat dog)"], ()),
    "sees-none": (["(sees self none)", "(sees none cat)"], ["(sees self cat)"], ()),
    "sees-same": (["(sees cat cat)"], ["(sees dog cat)", "(sees cat dog)"], ()),
    "mul-order": (["(* (gap #0) (raydist #0))"], ["(* (raydist #0) (gap #0))"], ("(raydist #0)", "(gap #0)")),
    "mul-needs-var": (["(* (raydist #0) p)", "(* p (gap #0))"], ["(* (raydist #0) (gap #0))"], ()),
    "mul-square-self": (["(* (alignment #0 w) (square (alignment #0 w)))",
                         "(* (square (alignment #0 w)) (alignment #0 w))"],
                        ["(* (alignment #0 w) (square (alignment #0 (dir self))))"], ()),
    "mul-x2-self": (["(* (raydist #0) (x2 (raydist #0)))", "(* (x2 (raydist #0)) (raydist #0))"],
                    ["(* (raydist #0) (x2 (gap #0)))"], ()),
    "mul-assoc-right": (["(* (gap #0) (* (raydist #0) (alignment #0 w)))"],
                        ["(* (raydist #0) (* (gap #0) (alignment #0 w)))"],
                        ("(raydist #0)", "(gap #0)", "(alignment #0 w)")),
    "mul-assoc-left": (["(* (* (raydist #0) (gap #0)) (alignment #0 w))"],
                       ["(* (raydist #0) (* (gap #0) (alignment #0 w)))"], ()),
    "mul-x2": (["(* (x2 (raydist #0)) (gap #0))", "(* (raydist #0) (x2 (gap #0)))"], ["(* (raydist #0) (gap #0))"],
               ()),
    "mul-constant": (["(* constant (raydist #0))"], ["(* (raydist #0) (gap #0))"], ()),
    "square-argument": (["(square p)", "(square (x2 p))"], ["(square (alignment #0 w))"], ()),
    "distance-order": (["(distance dog cat)"], ["(distance cat dog)"], ("cat", "dog")),
    "distance-none": (["(distance none cat)", "(distance cat none)"], ["(distance self cat)"], ()),
    # unreachable by types (distance takes objects), kept as the original has it
    "distance-nested": (["(distance (distance self cat) dog)"], ["(distance self cat)"], ()),
    "alignment-order": (["(alignment w #0)"], ["(alignment #0 w)"], ("#0", "w")),
    "alignment-var": (["(alignment w (to cat))"], ["(alignment #0 (to cat))", "(alignment (to cat) #0)"], ()),
    "alignment-contains": (["(alignment #0 (left #0))", "(alignment (- w #0) #0)"], ["(alignment #0 (to cat))"],
                           ()),
    "gap-var": (["(gap w)"], ["(gap #0)", "(gap (left #0))"], ()),
    "ray-maxdirection": (["(raydist (maxDirection (raydist #0)))", "(gap (left (maxDirection (raydist #0))))",
                          "(rundist (maxDirection (raydist #0)) Cat)"], ["(raydist (dir self))"], ()),
    "ray-difference": (["(raydist (- w (to cat)))", "(rundist (- w (to cat)) Cat)", "(gap (- #0 w))"],
                       ["(raydist w)", "(rundist (left w) Cat)"], ()),
    "x2-argument": (["(x2 (x2 p))", "(x2 (gap #0))", "(x2 (square p))", "(x2 (alignment #0 w))"],
                    ["(x2 p)", "(x2 (raydist w))"], ()),
    "rotate-argument": (["(left #0)", "(right (left w))", "(left (from cat))", "(left randomDirection)",
                         # the parser reads an unknown head as a template test: build it
                         Node("right", (Node("averageDirection", (parse("(raydist #0)"),)),))],
                        ["(left (to cat))", "(right (dir self))"], ()),
    "right-of-difference": (["(right (- w (to cat)))"], ["(left (- w (to cat)))"], ()),
    "rotate-rotated-difference": (["(left (- (left w) (to cat)))", "(right (- (right w) w))"],
                                  ["(left (- w (to cat)))"], ()),
    "dir-argument": (["(dir none)", "(dir (equipped cat))"], ["(dir cat)", "(dir self)"], ()),
    "offset-argument": (["(to self)", "(from none)", "(to (equipped cat))"], ["(to cat)", "(from dog)"], ()),
    "maxdirection-needs-ray": (["(maxDirection (alignment #0 w))"],
                               ["(maxDirection (raydist #0))", "(maxDirection (* (alignment #0 w) (gap #0)))"], ()),
    "maxdirection-root": (["(maxDirection (x2 (raydist #0)))", "(maxDirection (square (alignment #0 w)))"],
                          ["(maxDirection (raydist #0))"], ()),
    "maxdirection-nested": (["(maxDirection (raydist (maxDirection (raydist #0))))"],
                            ["(maxDirection (raydist #0))"], ()),
    "minus-same": (["(- w w)"], ["(- w (to cat))"], ()),
    "minus-nested": (["(- w (- w (to cat)))", "(- (+ w w) (to cat))"], ["(- w (to cat))"], ()),
    "minus-from-first": (["(- (from cat) w)"], ["(- w (from cat))"], ()),
    "minus-rotated-self": (["(- w (left w))", "(- (left w) w)", "(- (right w) w)"], ["(- (left w) (to cat))"], ()),
    "minus-rotated-second": (["(- (to cat) (left w))", "(- w (right (to cat)))"], ["(- (left w) (to cat))"], ()),
    "minus-random": (["(- w randomDirection)", "(- randomDirection w)"], ["(- w (to cat))"], ()),
    "minus-right-right": (["(- (right w) (right (to cat)))"], ["(- (left w) (right (to cat)))"], ()),
    "minus-to-from": (["(- (to cat) (from cat))", "(- (from cat) (to cat))"], ["(- (to cat) (from dog))"], ()),
    "minus-rotated-difference": (["(- (left (- w (to cat))) w)"], ["(- (left w) (to cat))"], ()),
    # ours
    "dead-free-var": (["(< (raydist #0) p)", "(aligned #0 w)", "(not (aligned #0 w))"],
                      ["(< (raydist w) p)", "(raydist #0)", "(left #0)"], ()),
}


def test_every_rule_has_an_example():
    assert set(EXAMPLES) == set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_what_each_rule_removes_and_keeps(name):
    removed, kept, order = EXAMPLES[name]
    rule = by_name(name)
    for text in removed:
        assert Built(order=order).verdict(text, [rule]) == name, text
    for text in kept:
        assert Built(order=order).verdict(text, [rule]) is None, text


def test_the_list_is_data():
    assert len(NAMES) == len(set(NAMES))
    for r in ANTIPATTERNS:
        assert r.origin in (ORIGINAL, OURS) and r.reason and "\n" not in r.reason
    assert OURS_NAMES == ("dead-free-var",)
    assert [r.name for r in ANTIPATTERNS if not r.switchable] == ["free-var-action"]
    # the original's rules come first, in ExpressionIsGood's order
    origins = [r.origin for r in ANTIPATTERNS]
    assert origins == sorted(origins, key=lambda o: o == OURS)
    with pytest.raises(KeyError):
        by_name("bogus")


def test_less_mirrors_kept_as_the_original():
    # the two `<` rules whose mirror test is a duplicate in ExpressionIsGood:
    # only one orientation is rejected, so node counts match the original's
    original = Matcher(G, ours=False).active
    for text in ("(< (alignment #0 w) (x2 p))", "(< (alignment #0 w) (distance self cat))"):
        assert Built().verdict(text, original) is None
        # an alignment always reads #0 (alignment-var), so either orientation is
        # a bool with #0 free, in no program: no candidate depends on the choice
        assert Built().verdict(text, Matcher(G).active) == "dead-free-var"


def test_switching_rules_off():
    g = G
    assert "go-to" not in Matcher(g, disabled=("go-to",)).names()
    assert not set(OURS_NAMES) & set(Matcher(g, ours=False).names())
    assert Matcher(g, enabled=False).names() == ["free-var-action"]
    with pytest.raises(KeyError, match="bogus"):
        Matcher(g, disabled=("bogus",))
    with pytest.raises(ValueError, match="cannot be switched off"):
        Matcher(g, disabled=("free-var-action",))


def test_game_patterns_remove_every_tree_containing_them():
    # a pattern naming what the grammar lacks (here the template test's
    # getTemplate) can equal nothing: reported, not applied
    g = wide_grammar(patterns=(parse("(== none cat)"), parse("(dir cat)"), parse("(Cat cat)")))
    m = Matcher(g)
    assert m.unmatchable == ["(== Cat (getTemplate cat))"]
    assert m.names()[:2] == ["pattern (== none cat)", "pattern (dir cat)"]
    st = Store(g, m).build(5)
    texts = {st.text(i) for i in range(len(st.key))}
    assert "(== none dog)" in texts and "(dir dog)" in texts
    assert not any("(== none cat)" in t or "(dir cat)" in t for t in texts)
    assert m.counts["pattern (== none cat)"] == 1 and m.counts["pattern (dir cat)"] == 1
    off = Store(g, Matcher(g, disabled=(PATTERNS,))).build(3)
    assert "(dir cat)" in {off.text(i) for i in range(len(off.key))}


def test_a_pattern_is_checked_before_the_rules():
    g = wide_grammar(patterns=(parse("(goto self)"),))
    # goto-target removes it too; the pattern comes first and is credited
    assert Built(g).verdict("(goto self)", Matcher(g).active) == "pattern (goto self)"
    assert Built(G).verdict("(goto self)", Matcher(G).active) == "goto-target"


def test_disabling_a_rule_adds_its_candidates():
    g = build_grammar(has_use=False, functions=["raydist"], sensors=[("cat", O)], templates=["Cat"])

    def cands(**kw):
        st = Store(g, Matcher(g, **kw), max_length=4)
        f = CandidateFilter(g)
        return [st.text(i) for i in st.actions() if f.reason(st, i) is None]

    on, off = cands(), cands(disabled=("go-to", "goto-target"))
    assert "(go (to cat))" not in on and "(go (to cat))" in off
    assert "(goto self)" in off and "(goto self)" not in on
    assert set(on) < set(off)


def test_core_and_function_rows_are_taken_from_the_dsl_table():
    assert [e.name for e in core_entries(True)][:3] == ["#0", "use", "go"]
    assert function_entry("rundist").args == (V, T)
