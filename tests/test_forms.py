"""dsl.forms: every grammar rule has a row, and every form a row claims
compiles an instance of the rule (the scalar form and the bytecode always,
the row's opcode the rule's last instruction; the vectorised maxDirection
body and the frame plan as their columns say)."""
from __future__ import annotations

import re

import pytest

from dsl.bytecode import compile_bytecode, disassemble
from dsl.compiler import HELPERS, compile_expr
from dsl.env import Env
from dsl.errors import DslError
from dsl.forms import FORMS, HAND, RANDOM_OPS, Const
from dsl.frames import NotPlannable, frame_plan
from dsl.grammar import RULES
from dsl.syntax import parse
from dsl.types import Type

ENV = Env(names={"s": (0, Type.FLOAT)}, templates=("A", "B"), effects=True, tiles=True)
POLICY_ENV = Env(names={"s": (0, Type.FLOAT)}, templates=("A", "B"), tiles=True)

# an instance of each argument type
SAMPLE = {"float": "1.5", "bool": "true", "vector": "(dir self)", "object": "self", "template": "A",
          "list": "all", "tile": '"E"', "action": "(go (dir self))", "void": "(reward 1)", "any": "(reward 1)",
          "name": "s"}
# the rows with no plain (name args...) instance
LITERAL = {"DBVAR": "(maxDirection (raydist #0))", "FLOAT": "1.5", "TILE_VALUE": '"E"', "TEMPLATE": "A",
           "LOAD": "s", "SEQ": "(seq (dir self) 1.5)", "IF": "(if true 1.5 2.5)",
           "MAX_DIRECTION": "(maxDirection (raydist #0))", "CLOSEST": "(closest self (== (getTemplate #0) A) all)",
           "EEQ_F": "(== 1.5 2.5)", "EEQ_T": "(== A B)", "STORE": "(= s 1.5)"}


def instance(rule) -> str:
    if rule.op in LITERAL:
        return LITERAL[rule.op]
    if not rule.args:
        return rule.name
    return "(" + " ".join([rule.name] + [SAMPLE[str(a)] for a in rule.args]) + ")"


def test_every_rule_has_one_row():
    assert set(FORMS) == {r.op for r in RULES}
    assert len(FORMS) == len(RULES)


def test_the_templates_call_only_exported_helpers():
    for op, f in FORMS.items():
        if f.scalar != HAND:
            for name in re.findall(r"\b(_[a-z_]+)\(", f.scalar):
                assert name in HELPERS, (op, name)


def test_the_random_rules_are_the_ones_that_draw():
    """RANDOM_OPS (what `impure` and the memo treat as drawing) are the rows
    whose scalar form calls the runtime's draws (`create` draws too, for its
    place and heading, but it is an effect, impure either way)."""
    draws = {op for op, f in FORMS.items() if re.search(r"rt\.(uniform|coin|random_direction)\(", f.scalar)}
    assert draws and draws == RANDOM_OPS


@pytest.mark.parametrize("rule", RULES, ids=lambda r: r.op)
def test_each_rule_compiles_in_its_forms(rule):
    f = FORMS[rule.op]
    text = instance(rule)
    node = parse(text)
    fn = compile_expr(node, ENV)                   # the scalar form: every rule
    assert fn.source
    prog = compile_bytecode(node, ENV)                # and the bytecode: every rule too
    if isinstance(f.bytecode, Const):
        assert f.bytecode.value in list(prog.consts)
    elif f.bytecode != HAND:
        assert disassemble(prog)[-2].split()[1] == f.bytecode, disassemble(prog)   # the last before HALT


# the rules a maxDirection body can read the direction through: a vector or a float argument
VECTOR_ARG = [r for r in RULES if r.ret in (Type.FLOAT, Type.VECTOR) and r.op not in ("MAX_DIRECTION", "UNIFORM")
              and any(str(a) in ("vector", "float") for a in r.args)]


def _body(rule) -> str:
    """A float maxDirection body that reads #0 through `rule` alone (a
    float argument gets `(raydist #0)`, whose row has an array form)."""
    args = []
    for a in rule.args:
        a = str(a)
        args.append("#0" if a == "vector" else "(raydist #0)" if a == "float" else SAMPLE[a])
    inner = "(" + " ".join([rule.name] + args) + ")"
    return inner if rule.ret is Type.FLOAT else f"(dotproduct {inner} (dir self))"


@pytest.mark.parametrize("rule", VECTOR_ARG, ids=lambda r: r.op)
def test_the_vector_column_says_which_maxdirection_bodies_vectorise(rule):
    fn = compile_expr(parse(f"(go (maxDirection {_body(rule)}))"), POLICY_ENV)
    vectorised = "_maxdir_vec" in fn.source
    assert FORMS["RAYDIST"].vector and FORMS["DOTPRODUCT"].vector
    assert vectorised == FORMS[rule.op].vector, fn.source


LITERALS = ("DBVAR", "FLOAT", "TILE_VALUE", "TEMPLATE", "LOAD")


@pytest.mark.parametrize("rule", [r for r in RULES if r.op not in LITERALS and r.ret in (
    Type.FLOAT, Type.BOOL, Type.VECTOR, Type.ACTION, Type.OBJECT)], ids=lambda r: r.op)
def test_the_frames_column_says_which_rules_a_plan_composes(rule):
    """Inside rules a plan composes, an instance of a rule the frames column
    composes is no leaf of the plan, and one of any other pure rule is a
    leaf; an impure one makes the policy unplannable."""
    text = instance(rule)
    wrap = {Type.FLOAT: "(if (< {} 1.0) (go (dir self)) (turn (dir self)))",
            Type.BOOL: "(if {} (go (dir self)) (turn (dir self)))",
            Type.VECTOR: "(go {})", Type.OBJECT: "(if (== {} self) (go (dir self)) (turn (dir self)))",
            Type.ACTION: "{}"}[rule.ret]
    assert all(FORMS[op].frames for op in ("IF_U", "LESS", "EEQ_O", "GO", "TURN")) and not FORMS["DIR"].frames
    node = parse(wrap.format(text))
    try:
        plan = frame_plan(node, POLICY_ENV)
    except NotPlannable:
        assert not FORMS[rule.op].frames
        return
    except DslError as exc:
        assert rule.requires == "use" or "effect" in str(exc), exc
        return
    leaves = {str(n) for n, _fn, _t in plan.leaves}
    assert leaves <= {"(dir self)", str(parse(text))}, leaves
    assert (str(parse(text)) in leaves) != FORMS[rule.op].frames, (rule.op, leaves)
