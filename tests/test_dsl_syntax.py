"""Parsing (with the original's sugar), printing, sizes, the grammar table,
and the one-line error messages."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dsl import RULES, DslError, Env, Node, Rule, Type, check, compile_expr, hole, parse, pretty, size, to_text
from dsl.grammar import BY_OP, CORE, FUNCTIONS, OVERLOADS, SUGAR
from tests.programs import program_env, random_program

ENV = Env(names={"goal": (0, Type.OBJECT), "cheese": (1, Type.OBJECT), "empty": (2, Type.BOOL),
                 "power": (3, Type.FLOAT), "wind": (4, Type.VECTOR)},
          templates=("Mouse", "Cat", "Cheese"), tiles=True)


def _error(text, env=ENV, expected=Type.ACTION) -> DslError:
    with pytest.raises(DslError) as info:
        check(parse(text, origin="p.dsl"), env, expected, source=text, origin="p.dsl")
    return info.value


# --- round trips -----------------------------------------------------------------

@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_round_trip_generated_programs(seed):
    env = program_env()
    node = random_program(seed, Type.ACTION, env, max_depth=5)
    text = to_text(node)
    assert parse(text) == node
    assert to_text(parse(text)) == text
    assert parse(pretty(node, width=20)) == node
    assert parse("\n  " + text.replace(" ", "\n\t ") + "  \n") == node
    assert check(node, env, Type.ACTION) is Type.ACTION
    assert size(parse(text)) == size(node)


def test_canonical_text_is_desugared():
    assert to_text(parse(" ( go\n ( to   goal ) ) ; comment\n")) == "(go (to goal))"
    assert to_text(parse("(go left)")) == "(go (left (dir self)))"
    assert to_text(parse("(go (right))")) == "(go (right (dir self)))"
    assert to_text(parse("dir")) == "(dir self)"
    assert to_text(parse("(dir)")) == "(dir self)"
    assert to_text(parse("(== none equipped)")) == "(== none (equipped self))"
    assert to_text(parse("(!= a b)")) == "(not (== a b))"
    assert to_text(parse("(Cat #0)")) == "(== Cat (getTemplate #0))"
    assert to_text(parse("(-= timer 1.0)")) == "(= timer (- timer 1))"
    assert to_text(parse("(and a b c)")) == "(and a (and b c))"
    assert to_text(parse("(or a)")) == "a"
    assert to_text(parse("(seq a)")) == "a"
    assert to_text(parse("(if a b c d e)")) == "(if a b (if c d e))"
    assert to_text(parse("(if a b c d)")) == "(if a b (if c d))"
    assert to_text(parse("(use)")) == "use"
    assert to_text(hole(Type.FLOAT)) == "HOLE:float"
    assert parse("HOLE:boolean").hole is Type.BOOL


def test_literals():
    n = parse("(reward -13.8)")
    assert n.args[0].value == -13.8 and n.args[0].is_number
    assert parse("1e-3").value == 0.001
    assert to_text(parse("3.0")) == "3"
    assert to_text(parse("(uniform 0 600)")) == "(uniform 0 600)"
    t = parse('(changeTileTo "E")').args[0]
    assert t.value == "E" and t.is_tile_code and to_text(t) == '"E"'
    assert parse("(- x)").args[0].op == "x"          # '-' alone is the operator
    assert check(parse("(< 3 power)"), ENV, Type.BOOL) is Type.BOOL


def test_pretty_breaks_long_forms():
    text = ("(if (< (distance self goal) (raydist (to goal))) (goto goal) "
            "(go (maxDirection (* (raydist #0) (alignment #0 (to goal))))))")
    out = pretty(parse(text), width=40)
    assert len(out.splitlines()) > 1
    assert all(len(line) <= 60 for line in out.splitlines())
    assert to_text(parse(out)) == text


# --- size: the original's node count after desugaring ------------------------------------

@pytest.mark.parametrize("text,n", [
    ("use", 1), ("(go (to goal))", 3), ("(rundist #0 Cat)", 3), ("(if empty (goto goal) use)", 5),
    ("(go (maxDirection (raydist #0)))", 4), ("(go dir)", 3), ("(go (dir))", 3), ("(left)", 3),
    ("left", 3), ("(equipped)", 2), ("(!= goal none)", 4), ("(Cat goal)", 4),
    ("(Cat (beamcast dir))", 6), ("(and empty empty empty)", 5), ("(or empty)", 1),
    ("(if empty use empty use use)", 7), ("(-= power 1.0)", 4), ("(= power 1)", 2),
    ("(seq (= power 1) (reward 2))", 5), ("constant", 1), ('(changeTileTo "E")', 2),
    # the original's MouseCats file policy
    ("(if (< constant (rundist (dir self) Cat)) (go (- (left (maxDirection (rundist #0 Cat))) "
     "(maxDirection (raydist (left (- (dir cat) #0)))))) (if (< (raydist (dir self)) "
     "(x2 (raydist (to cat)))) (if (< constant (rundist (to cat) Cat)) (goto cat) "
     "(go (maxDirection (rundist #0 Cat)))) (go (dir self))))", 47),
])
def test_size_counts_desugared_nodes(text, n):
    assert size(parse(text)) == n


# --- the grammar table --------------------------------------------------------------------

def test_core_is_the_originals_grammar_in_order():
    assert [r.name for r in CORE] == [
        "#0", "use", "go", "goto", "==", "<", "*", "square", "distance", "alignment", "constant",
        "x2", "self", "none", "dir", "left", "right", "to", "from", "-", "maxDirection", "false",
        "true", "if"]
    assert [r.op for r in CORE if r.name in ("==", "-", "*", "if")] == ["EEQ_O", "MULT_FF", "MINUS_VV", "IF_U"]
    assert {r.name for r in FUNCTIONS} >= {"raydist", "turn", "rundist", "gap", "tile", "aligned"}


def test_grammar_rows_are_consistent():
    assert len({r.op for r in RULES}) == len(RULES)
    for r in RULES:
        assert isinstance(r, Rule)
        assert r.group in ("core", "function", "script")
        assert not (r.effect and r.group != "script"), r
        if r.binds:
            k, t = r.binds
            assert 0 <= k < r.arity and t in (Type.VECTOR, Type.OBJECT)
        assert r.least <= r.arity
    assert BY_OP["MAX_DIRECTION"].binds == (0, Type.VECTOR)
    assert BY_OP["FOREACH"].binds == (1, Type.OBJECT)
    assert BY_OP["CLOSEST"].binds == (1, Type.OBJECT)
    assert BY_OP["CLOSEST_T"].binds is None
    assert {r.op for r in OVERLOADS["=="]} == {"EEQ_O", "EEQ_T", "EEQ_F"}
    assert {r.op for r in OVERLOADS["position"]} == {"POSITION_FF", "POSITION_V"}
    assert BY_OP["TILE"].requires == "tiles" and BY_OP["PAR"].requires == "tiles"
    assert BY_OP["USE"].requires == "use"
    assert "!=" in SUGAR and "-=" in SUGAR


# --- errors ------------------------------------------------------------------------------------

@pytest.mark.parametrize("text,where,fragment", [
    ("(go (to goal)", "1:14", "unclosed '(' opened at 1:1"),
    ("(go (to goal)))", "1:15", "unexpected ')' after"),
    ("", "1:1", "empty program"),
    ("(go\n  (raydist))", "2:3", "'raydist' takes 1 argument(s)"),
    ("(go (to goal) self)", "1:1", "'go' takes 1 argument(s)"),
    ("(self goal)", "1:1", "'self' is a terminal"),
    ('(changeTileTo "EE")', "1:15", "one character"),
    ("(() use)", "1:2", "expected an operator name"),
    ("(3 use)", "1:2", "cannot be an operator"),
])
def test_parse_and_arity_errors_name_line_and_column(text, where, fragment):
    err = _error(text)
    assert err.one_line().startswith(f"p.dsl:{where}: ")
    assert fragment in err.one_line()
    assert "\n" not in err.one_line()


def test_error_shows_caret_under_the_column():
    err = _error("(go\n  (raydist))")
    assert str(err).splitlines()[-1] == "    ^"


@pytest.mark.parametrize("text,expected,fragment", [
    ("(go (distance self goal))", Type.ACTION, "argument 1 of 'go' must be a vector, got a float"),
    ("(goto gaol)", Type.ACTION, "unknown name 'gaol' (did you mean 'goal'?)"),
    ("(distance self goal)", Type.ACTION, "a policy must be an action; this is a float"),
    ("(go #0)", Type.ACTION, "'#0' is not bound"),
    ("(go (maxDirection (raydist #1)))", Type.ACTION, "'#1' is not bound: only #0..#0"),
    ("(go (maxDirection (raydist dir)))", Type.ACTION, "must depend on its direction #0"),
    ("(if (Dog goal) use use)", Type.ACTION, "unknown function or template 'Dog'"),
    ("(go (raydsit dir))", Type.ACTION, "unknown function or template 'raydsit' (did you mean 'raydist'?)"),
    ("(if (reward 1) use use)", Type.ACTION, "'reward' has an effect"),
    ("(seq (= power 2) use)", Type.ACTION, "'=' has an effect"),
    ("(closest self goal all)", Type.OBJECT, "argument 2 of 'closest' must be a template"),
    ("(closest self (Cat #0) goal)", Type.OBJECT, "argument 3 of 'closest' must be all or allVisible"),
    ("(closest self (to #0) all)", Type.OBJECT, "argument 2 of 'closest' must be a predicate"),
    ("(== goal power)", Type.BOOL, "'==' takes (== object object) or (== template template) or"),
    ("(- goal)", Type.FLOAT, "argument 1 of '-' must be a float, got an object"),
    ("(go (to Cat))", Type.ACTION, "argument 1 of 'to' must be an object, got a template"),
    ("(goal self)", Type.ACTION, "unknown function or template 'goal'"),
    ("(raydist HOLE:vector)", Type.FLOAT, "only allowed in a sketch"),
])
def test_type_errors(text, expected, fragment):
    err = _error(text, expected=expected)
    assert fragment in err.one_line(), err.one_line()
    assert "\n" not in err.one_line()


def test_effects_and_tiles_need_the_env():
    scripts = ENV.replace(effects=True)
    assert check(parse("(seq (= power 2) (reward power) use)"), scripts, Type.ACTION) is Type.ACTION
    e = _error("(= power (to goal))", scripts, Type.VOID)
    assert "'power' is a float; cannot set it to a vector" in e.one_line()
    e = _error("(= nope 1)", scripts, Type.VOID)
    assert "must be a sensor or let" in e.one_line()
    notiles = ENV.replace(tiles=False)
    assert "'tile' needs a game with tiles" in _error("(if (tile dir) use use)", notiles).one_line()
    e = _error('(par "E" "G")', notiles.replace(effects=True), Type.VOID)
    assert "'par' needs a game with tiles" in e.one_line()


def test_holes_only_in_sketches_and_never_compiled():
    sketch = ENV.replace(holes=True)
    node = parse("(if empty (go HOLE:vector) (goto goal))")
    assert check(node, sketch, Type.ACTION) is Type.ACTION
    with pytest.raises(DslError, match="must be a vector, got a float"):
        check(parse("(go HOLE:float)"), sketch, Type.ACTION)
    with pytest.raises(DslError, match="hole cannot be compiled"):
        compile_expr(node, sketch)
    with pytest.raises(DslError, match="a bare HOLE is read only by a sketch search"):
        parse("(go HOLE)")          # a sketch reads a bare HOLE itself (synth.sketch)
    with pytest.raises(DslError, match="a hole needs a type"):
        parse("(go HOLE:)")
    with pytest.raises(DslError, match="a hole needs a type"):
        parse("(go HOLE:colour)")
    with pytest.raises(DslError, match=r"1:12: a control character \(U\+0000\)"):
        parse("(goto goal)\x00")
    with pytest.raises(DslError, match="the number 1e400 is too large"):
        parse("(< 1e400 (distance self goal))")
    # a name like HOLEY is an ordinary name
    env = Env(names={"HOLEY": (0, Type.OBJECT)})
    assert check(parse("(goto HOLEY)"), env, Type.ACTION) is Type.ACTION


def test_statement_if_and_action_if():
    scripts = ENV.replace(effects=True)
    assert check(parse("(if empty (reward 1))"), scripts) is Type.VOID
    assert check(parse("(if empty use)"), scripts) is Type.ACTION
    assert check(parse("(if empty use (reward 1))"), scripts) is Type.ACTION     # void branch: PASS
    assert check(parse("(if empty (create Cat) (reward 1))"), scripts) is Type.VOID
    assert check(parse("(seq (reward 1) (goto goal))"), scripts) is Type.ACTION
    assert check(parse("(seq (reward 1) (create Cat))"), scripts) is Type.OBJECT


def test_expected_void_accepts_any_statement():
    scripts = ENV.replace(effects=True)
    assert check(parse("(create Cat)"), scripts, Type.VOID) is Type.OBJECT


def test_deep_nesting_is_a_clear_error():
    text = "use"
    for _ in range(100):
        text = f"(if empty {text} use)"
    with pytest.raises(DslError, match="nests more than"):
        parse(text)


def test_nodes_are_structural():
    a, b = parse("(go (to goal))"), Node("go", (Node("to", (Node("goal"),)),))
    assert a == b and hash(a) == hash(b) and a.pos == (1, 1) and b.pos is None
    assert [n.op for n in a.walk()] == ["go", "to", "goal"]
