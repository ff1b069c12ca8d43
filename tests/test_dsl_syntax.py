"""Parsing, printing, sizes, and the error messages of the policy language."""
import pytest
from hypothesis import given, settings

from dsl import DslError, Signature, Type, compile_node, compile_program, hole, parse, pretty, size, to_text, typecheck
from dsl.grammar import BY_NAME, RULES
from tests.programs import expressions, programs

SIG = Signature.from_strings({"goal": "object", "cheese": "object", "empty": "bool",
                              "amAttacker": "bool", "power": "float", "wind": "vector"},
                             templates=["cat", "cheese_t"], features=["tiles", "equipment"])


@settings(max_examples=300, deadline=None)
@given(programs(SIG, depth=5))
def test_round_trip_generated_programs(node):
    text = to_text(node)
    assert parse(text) == node
    assert to_text(parse(text)) == text
    # whitespace and newlines are free; the pretty form reads back the same
    assert parse(pretty(node, width=20)) == node
    assert parse("\n  " + text.replace(" ", "\n\t ") + "  \n") == node
    assert typecheck(node, SIG) is Type.ACTION


@settings(max_examples=100, deadline=None)
@given(expressions(SIG, Type.VECTOR, depth=3))
def test_holes_round_trip_in_any_position(vec):
    sketch = parse(f"(if empty (go {to_text(vec)}) (go HOLE:vector))")
    assert to_text(parse(to_text(sketch))) == to_text(sketch)
    assert typecheck(sketch, SIG, allow_holes=True) is Type.ACTION


def test_canonical_text():
    assert to_text(parse(" ( go\n ( to   goal ) ) ; comment\n")) == "(go (to goal))"
    assert to_text(hole(Type.FLOAT)) == "HOLE:float"
    assert parse("HOLE:boolean").hole is Type.BOOL


def test_pretty_breaks_long_forms():
    text = ("(if (< (distance self goal) (raydist (to goal))) (goto goal) "
            "(go (maxDirection (* (raydist #0) (alignment #0 (to goal))))))")
    out = pretty(parse(text), width=40)
    assert len(out.splitlines()) > 1
    assert all(len(line) <= 60 for line in out.splitlines())
    assert to_text(parse(out)) == text


def test_size_is_node_count():
    assert size(parse("use")) == 1
    assert size(parse("(go (to goal))")) == 3
    assert size(parse("(rundist #0 cat)")) == 3
    assert size(parse("(if empty (goto goal) use)")) == 5
    assert parse("(go (maxDirection (raydist #0)))").size == 4


def test_grammar_table_is_complete_and_consistent():
    names = [r.name for r in RULES]
    assert len(names) == len(set(names))
    paper = "go goto use if < == aligned tile 2.5 x2 * distance alignment gap raydist rundist " \
            "self none #0 dir left right to from - maxDirection not equipped"
    assert set(paper.split()) == set(names)
    assert [r.name for r in RULES if r.binds] == ["maxDirection"]
    assert BY_NAME["rundist"].args == (Type.VECTOR, Type.TEMPLATE)


def _error(text, sig=SIG, **kw):
    with pytest.raises(DslError) as info:
        compile_program(text, sig, **kw)
    return info.value


@pytest.mark.parametrize("text, where, fragment", [
    ("(go (to goal)", (1, 14), "unclosed '('"),
    ("(go (to goal)))", (1, 15), "unexpected ')' after the end"),
    (")", (1, 1), "unexpected ')'"),
    ("", (1, 1), "empty program"),
    ("()", (1, 2), "expected an operator name"),
    ("(go)", (1, 1), "'go' takes 1 argument(s) (vector), got 0"),
    ("(use)", (1, 1), "has no arguments"),
    ("(go (to goal) (to goal))", (1, 1), "'go' takes 1 argument(s)"),
    ("(if empty use)", (1, 1), "'if' takes 3 argument(s)"),
])
def test_parse_and_arity_errors_name_line_and_column(text, where, fragment):
    err = _error(text)
    assert (err.line, err.col) == where
    assert fragment in err.message
    assert f"program:{where[0]}:{where[1]}:" in err.one_line()
    assert "\n" not in err.one_line()


def test_parse_error_shows_caret_under_the_column():
    err = _error("(if empty\n    (go (to goal))\n    use))")
    assert (err.line, err.col) == (3, 9)
    lines = str(err).splitlines()
    assert lines[-2].strip() == "use))"
    assert lines[-1].index("^") - lines[-2].index("u") == 4  # the second ")"


def test_type_error_names_subexpression_expected_and_actual():
    err = _error("(go (distance self goal))")
    assert err.message == "argument 1 of 'go' must be vector, got float: (distance self goal)"
    assert (err.line, err.col) == (1, 5)


def test_unknown_sensor_lists_sensors_with_suggestion():
    err = _error("(goto gaol)")
    assert "unknown name 'gaol' (did you mean 'goal'?)" in err.message
    assert "goal: object" in err.message and "empty: bool" in err.message


def test_program_that_is_not_an_action():
    assert "a program must be an action; this is a float" in _error("(distance self goal)").message
    assert "this is an object" in _error("goal").message


def test_lambda_variable_outside_maxdirection():
    assert "only defined inside maxDirection" in _error("(go #0)").message


def test_template_position_rules():
    assert "must be a template name" in _error("(go (maxDirection (rundist #0 goal)))").message
    assert "can only be the second argument of rundist" in _error("(goto cat)").message


def test_feature_constructs_need_the_feature():
    plain = Signature.from_strings({"goal": "object"})
    assert "needs a game with tiles" in _error("(if (tile (to goal)) use use)", plain).message
    assert "needs a game with equipment" in _error("(goto (equipped self))", plain).message
    assert "needs a game with templates" in _error(
        "(go (maxDirection (rundist #0 goal)))", plain).message


def test_holes_only_in_sketches():
    assert "only allowed in a sketch" in _error("(go HOLE:vector)").message
    with pytest.raises(DslError, match="hole needs a type"):
        parse("(go HOLE)")
    with pytest.raises(DslError, match="hole needs a type"):
        parse("(go HOLE:colour)")
    with pytest.raises(DslError, match="must be vector, got float"):
        typecheck(parse("(go HOLE:float)"), SIG, allow_holes=True)
    with pytest.raises(DslError, match="cannot run"):
        compile_node(parse("(go HOLE:vector)"), SIG, checked=True)


def test_a_sensor_may_begin_with_hole():
    # only HOLE and HOLE:type are holes; a name like HOLEY is an ordinary sensor
    sig = Signature.from_strings({"HOLEY": "object"})
    node = parse("(goto HOLEY)")
    assert node.args[0].op == "HOLEY" and typecheck(node, sig) is not None


def test_unknown_numeric_constant():
    assert "unknown name '3'" in _error("(if (< 3 power) use use)").message


def test_signature_validation():
    with pytest.raises(DslError, match="reserved"):
        Signature.from_strings({"go": "object"})
    with pytest.raises(DslError, match="which no construct consumes"):
        Signature.from_strings({"lawn": "tile"})
    with pytest.raises(DslError, match="unknown type"):
        Signature.from_strings({"goal": "thing"})
    with pytest.raises(DslError, match="needs a type"):
        Signature.from_strings(["goal"])
    with pytest.raises(DslError, match="unknown feature"):
        Signature.from_strings({}, features=["jetpack"])
    with pytest.raises(DslError, match="clashes"):
        Signature.from_strings({}, templates=["go"])


def test_a_template_may_share_a_sensors_name():
    sig = Signature.from_strings({"cat": "object"}, templates=["cat"])
    node = parse("(if (< (rundist (to cat) cat) 2.5) (go (from cat)) (goto cat))")
    assert typecheck(node, sig) is Type.ACTION


def test_deep_nesting_is_a_clear_error():
    text = "use"
    for _ in range(120):
        text = f"(if empty {text} use)"
    with pytest.raises(DslError, match="nests 'if' more than"):
        compile_program(text, SIG)
