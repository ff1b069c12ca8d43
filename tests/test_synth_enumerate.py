"""The search grammar per game and the bottom-up enumeration: the original's
grammar order, `Helper.Partitions` order, the odometer with the last child
fastest, ids in creation order, #0 scoping, the first candidates of a game
spelled out, and the invariants (size bound, lazy vs full build, counting vs
building, no duplicates, every tree well typed)."""
from itertools import product
from math import comb

import pytest

from beyond_grid.spec import GameSpec, SensorSpec, Shape, TemplateSpec
from dsl.grammar import RULES
from dsl.syntax import Node, parse, to_text
from dsl.types import Type
from synth.counts import count_space, counts
from synth.enumerate import Store, partitions
from synth.filter import CandidateFilter
from synth.grammar import OP, Entry, SearchGrammar, build_grammar, search_grammar
from synth.matcher import Matcher

A, B, F, V, O = Type.ACTION, Type.BOOL, Type.FLOAT, Type.VECTOR, Type.OBJECT
CORE = ["#0", "use", "go", "goto", "==", "<", "*", "square", "distance", "alignment", "constant", "x2",
        "self", "none", "dir", "left", "right", "to", "from", "-", "maxDirection", "false", "true", "if"]


def spec(functions=("raydist", "turn", "rundist"), on_use=None, sensors=(("cat", O, False),),
         patterns=("(== none cat)",), search=None, templates=("Mouse", "Cat"), policy="(go (from cat))"):
    """A hand-built GameSpec: the player Mouse and the other templates."""
    sh = Shape("sphere", (0.6,))
    sens = tuple(SensorSpec(n, parse("self"), t, i, req) for i, (n, t, req) in enumerate(sensors))
    me = TemplateSpec("Mouse", 0, sh, sensors=sens, functions=tuple(functions),
                      patterns=tuple(parse(p) for p in patterns), template_names=templates,
                      on_use=None if on_use is None else parse(on_use))
    others = tuple(TemplateSpec(n, i, sh, template_names=templates) for i, n in enumerate(templates) if i)
    return GameSpec("Stub", "stub.yaml", "", 9, 9, 100, (3, 4, 5), (me,) + others, "Mouse",
                    search=search or {"length": 8, "max_length": 8}, policies={"original": policy})


def mousecats():
    return search_grammar(spec())


def candidates(g, n, **kw):
    st = Store(g, Matcher(g, **kw), max_length=n)
    filt = CandidateFilter(g)
    return st, [i for i in st.actions() if filt.reason(st, i) is None]


# --- the grammar ------------------------------------------------------------------

def test_core_rows_are_the_originals_in_record_grammar_order():
    assert [r.name for r in RULES if r.group == "core"] == CORE


def test_grammar_order_core_functions_sensors_templates():
    g = search_grammar(spec(sensors=(("cat", O, False), ("n", B, False)), templates=("Mouse", "Cat", "Cheese")))
    names = [e.name for e in g.entries]
    core = [n for n in CORE if n != "use"]          # no onUse: no use
    assert names == core + ["raydist", "turn", "rundist", "cat", "n", "Cat", "Cheese"]
    kinds = {e.name: e.kind for e in g.entries}
    assert kinds["cat"] == "sensor" and kinds["Cat"] == "template" and kinds["go"] == OP
    types = {e.name: e.ret for e in g.entries}
    assert types["cat"] is O and types["n"] is B and types["Cat"] is Type.TEMPLATE
    # the rows come from the DSL's table, overloads resolved to the original's
    e = {x.name: x for x in g.entries}
    assert e["=="].args == (O, O) and e["-"].args == (V, V) and e["*"].args == (F, F)
    assert e["if"].args == (B, A, A) and e["x2"].args == (F,) and e["maxDirection"].binds
    assert not any(x.binds for x in g.entries if x.name != "maxDirection")


def test_use_only_where_the_player_has_an_onuse():
    g = search_grammar(spec(on_use="(reward 1)"))
    assert [e.name for e in g.entries][:3] == ["#0", "use", "go"] and g.has_use
    assert "use" not in [e.name for e in mousecats().entries]


def test_functions_in_the_specs_order_and_bad_functions_refused():
    g = search_grammar(spec(functions=("gap", "raydist", "aligned")))
    names = [e.name for e in g.entries]
    assert names[names.index("if") + 1:names.index("cat")] == ["gap", "raydist", "aligned"]
    with pytest.raises(ValueError, match="no construct"):
        search_grammar(spec(functions=("warp",)))
    with pytest.raises(ValueError, match="effect"):
        search_grammar(spec(functions=("reward",)))


def test_search_settings_come_from_the_spec():
    g = search_grammar(spec(search={"length": 5, "max_length": 9, "min_length": 4},
                            sensors=(("cat", O, True),)))
    assert (g.min_length, g.max_length, g.required) == (4, 9, ("cat",))
    assert [to_text(p) for p in g.patterns] == ["(== none cat)"]


# --- enumeration order ---------------------------------------------------------------

def test_partitions_are_the_originals_helper_partitions():
    # divider positions ascending: lexicographic order of the parts
    assert partitions(4, 2) == [(1, 3), (2, 2), (3, 1)]
    assert partitions(4, 3) == [(1, 1, 2), (1, 2, 1), (2, 1, 1)]
    assert partitions(2, 3) == [] and partitions(5, 1) == [(5,)]
    assert len(partitions(9, 3)) == comb(8, 2)
    with pytest.raises(ValueError):
        partitions(3, 0)


TOY = SearchGrammar((Entry("x", OP, A), Entry("f", OP, A, (A, A))))


def catalan(k):
    return comb(2 * k, k) // (k + 1)


def test_toy_grammar_counts_and_odometer_order():
    st = Store(TOY).build(9)
    acts = [to_text(st.node(i)) for n in range(1, 10) for i in st.bags[A][n]]
    for n in range(1, 10):
        assert len(st.bags[A][n]) == (catalan((n - 1) // 2) if n % 2 else 0)
    # length 5: composition (1, 3) before (3, 1); length 7: the last child fastest
    assert acts[:4] == ["x", "(f x x)", "(f x (f x x))", "(f (f x x) x)"]
    assert acts[4:9] == ["(f x (f x (f x x)))", "(f x (f (f x x) x))", "(f (f x x) (f x x))",
                         "(f (f x (f x x)) x)", "(f (f (f x x) x) x)"]
    assert count_space(TOY, 9)["actions"][1:] == [len(st.bags[A][n]) for n in range(1, 10)]


def test_ids_are_creation_order_length_by_length():
    st = Store(mousecats(), None).build(3)
    assert [st.text(i) for i in range(8)] == ["#0", "constant", "self", "none", "false", "true", "cat", "Cat"]
    assert st.length == sorted(st.length)
    for i, ch in enumerate(st.ch):
        assert all(c < i for c in ch)


def test_the_first_candidates_of_a_mousecats_like_game():
    st, ids = candidates(mousecats(), 5)
    got = [st.text(i) for i in ids]
    assert got == [
        "(goto cat)",                                   # 2: self and none are no goto targets
        "(go (dir self))", "(go (dir cat))", "(go (from cat))",        # 3: (go (to cat)) is goto's
        "(go (left (dir self)))", "(go (left (dir cat)))", "(go (left (to cat)))",      # 4
        "(go (right (dir self)))", "(go (right (dir cat)))", "(go (right (to cat)))",
        "(go (maxDirection (raydist #0)))",
        "(go (left (maxDirection (raydist #0))))", "(go (right (maxDirection (raydist #0))))",  # 5
        "(go (maxDirection (rundist #0 Cat)))",
    ]


def test_maxdirection_binds_the_free_var():
    st = Store(mousecats(), Matcher(mousecats())).build(5)
    by_text = {st.text(i): i for i in range(len(st.key))}
    assert st.free[by_text["#0"]] and st.free[by_text["(raydist #0)"]]
    assert not st.free[by_text["(maxDirection (raydist #0))"]]
    assert not st.free[by_text["(go (maxDirection (raydist #0)))"]]
    assert "(go #0)" not in by_text and "(turn #0)" not in by_text       # actions are closed
    assert "(maxDirection (raydist (dir self)))" not in by_text            # the body must read #0


# --- invariants ------------------------------------------------------------------------

def well_typed(node, g, t, bound=False):
    e = g.entries[g.index[g.key_of(node.op)]]
    if node.op == "#0" and not bound:
        return False
    return e.ret is t and all(well_typed(a, g, at, bound or e.binds) for a, at in zip(node.args, e.args)) \
        and len(node.args) == e.arity


def top_down(g, t, n, bound):
    """Every tree of type t and size n, from the root down (independent of the store)."""
    out = []
    for e in g.entries:
        if e.ret is not t:
            continue
        if not e.args:
            if n == 1 and (e.name != "#0" or bound):
                out.append(Node(e.name))
            continue
        for parts in partitions(n - 1, e.arity):
            kids = [top_down(g, at, s, bound or e.binds) for at, s in zip(e.args, parts)]
            out += [Node(e.name, tuple(k)) for k in product(*kids)]
    return out


def test_without_antipatterns_the_actions_are_every_closed_well_typed_tree():
    g = mousecats()
    st = Store(g, Matcher(g, enabled=False)).build(5)
    got = [st.node(i) for n in range(1, 6) for i in st.bags[A][n]]
    want = [p for n in range(1, 6) for p in top_down(g, A, n, False)]
    assert len(got) == len(set(got)) and set(got) == set(want)


def test_with_antipatterns_no_duplicates_and_every_tree_well_typed():
    g = mousecats()
    st = Store(g, Matcher(g)).build(8)
    nodes = [st.node(i) for i in range(len(st.key))]
    assert len(nodes) == len(set(nodes))
    for i in st.bags[A][8]:
        assert well_typed(st.node(i), g, A)


def test_size_bound_and_lazy_building_change_nothing():
    g = mousecats()
    _, ids = candidates(g, 9)
    lazy_st, _ = candidates(g, 9)
    full = Store(g, Matcher(g), bound=False).build(9)
    filt = CandidateFilter(g)
    want = [full.text(i) for n in range(1, 10) for i in full.bags[A][n] if filt.reason(full, i) is None]
    assert [lazy_st.text(i) for i in ids] == want
    # the bound leaves out what no action of length 9 can hold
    assert full.count(F, 9) > 0 and lazy_st.count(F, 9) == 0 and lazy_st.count(F, 5) == full.count(F, 5)


def test_dead_free_var_is_exact():
    # ours: free bools can sit in no program, so removing them changes no candidate
    g = search_grammar(spec(functions=("raydist", "aligned", "tile")))
    st_on, on = candidates(g, 9)
    st_off, off = candidates(g, 9, disabled=("dead-free-var",))
    assert [st_on.text(i) for i in on] == [st_off.text(i) for i in off]
    assert st_on.matcher.counts["dead-free-var"] > 0
    assert len(st_on.key) < len(st_off.key)


def test_counting_matches_building_without_antipatterns():
    g = search_grammar(spec(on_use="(reward 1)", sensors=(("cat", O, True), ("n", B, False))))
    raw = count_space(g, 6)
    st = Store(g, Matcher(g, enabled=False), bound=False).build(6)
    filt = CandidateFilter(g)
    assert raw["all"][1:] == st.built[1:]
    assert raw["actions"][1:] == st.goal_built[1:]
    assert raw["candidates"][1:] == [sum(1 for i in st.bags[A][n] if filt.reason(st, i) is None)
                                     for n in range(1, 7)]


def test_counts_table():
    table = counts(spec(), 7)
    rows = table["rows"]
    assert [r["size"] for r in rows] == list(range(1, 8))
    for r in rows:
        assert r["all_kept"] <= r["all"] and r["actions_kept"] <= r["actions"]
        assert r["candidates_kept"] <= r["candidates"]
    assert [r["candidates_kept"] for r in rows][:5] == [0, 1, 3, 7, 3]
    assert table["pruned"] == sum(table["pruned_by"].values())
    for name, per_size in table["pruned_by_size"].items():
        assert sum(per_size) == table["pruned_by"][name]
    assert table["pruned_by"]["pattern (== none cat)"] == 1
    without_ours = counts(spec(), 7, ours=False)
    assert "dead-free-var" not in without_ours["pruned_by"]


def test_build_grammar_refuses_a_name_twice():
    with pytest.raises(ValueError, match="twice"):
        SearchGrammar((Entry("x", OP, A), Entry("x", OP, A)))
    # a sensor may share a template's name: they are told apart
    g = build_grammar(has_use=False, sensors=[("Cat", O)], templates=["Cat"])
    assert g.key_of("Cat") == "$Cat"
