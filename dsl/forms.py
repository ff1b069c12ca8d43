"""Where each grammar rule's meaning is written, per form: one row per rule
of `dsl.grammar` (keyed by its op), one column per form. A new construct is
a grammar row, a row here, and the code its columns name.

The forms:

* `scalar`: `dsl.compiler`'s Python, the reference meaning. A template
  (the arguments' source filled in, in order), or HAND: written by
  `dsl.compiler.ScalarGen` (literals, binders, control, the loops, the rules
  whose value needs a temporary).
* `bytecode`: `dsl.bytecode`, run by `beyond_grid.native.vm`. An opcode (the
  arguments pushed in order, then the opcode), Const(v) (a constant
  pushed), or HAND (the emitter's own code: control, loops, `=`).
* `vector`: the rule has an array form over maxDirection's 32 directions
  (`dsl.compiler`'s vectorised body); a body using any other rule of the
  direction takes the scalar loop.
* `frames`: `dsl.frames` composes the rule over recorded calls (numpy);
  every other rule is a leaf, evaluated by its scalar form.

`dsl.branches` (the replay's probe compiler) is the scalar form with the
branch outcomes and sensor reads recorded. tests/test_forms.py checks the
table against the grammar and compiles an instance of every rule in every
form its row claims.
"""
from __future__ import annotations

from typing import NamedTuple

from dsl.grammar import CONSTANT
from dsl.syntax import Node

HAND = "hand"


class Const(NamedTuple):
    value: float


class Forms(NamedTuple):
    scalar: str                 # a template, or HAND
    bytecode: str | Const       # an opcode name, Const, or HAND
    vector: bool = False
    frames: bool = False


FORMS: dict[str, Forms] = {
    "DBVAR": Forms(HAND, HAND),
    "USE": Forms("_use(rt, me)", "USE", frames=True),
    "GO": Forms("_go({})", "GO", frames=True),
    "GOTO": Forms("_goto(rt, me, {})", "GOTO"),
    "EEQ_O": Forms("({} == {})", "EQ", frames=True),
    "LESS": Forms("({} < {})", "LESS", frames=True),
    "MULT_FF": Forms("({} * {})", "MUL", vector=True, frames=True),
    "SQUARE": Forms(HAND, "SQUARE", vector=True, frames=True),
    "DISTANCE_OO": Forms("_distance(rt, {}, {})", "DISTANCE"),
    "ALIGNMENT_VV": Forms(HAND, "ALIGNMENT", vector=True, frames=True),
    "CONSTANT": Forms(HAND, Const(CONSTANT), frames=True),
    "X2_F": Forms("(2.0 * {})", "X2", vector=True, frames=True),
    "SELF": Forms("me", HAND, frames=True),
    "NONE": Forms("-1", Const(-1.0), frames=True),
    "DIR": Forms(HAND, "DIR"),
    "LEFT": Forms(HAND, "LEFT", vector=True, frames=True),
    "RIGHT": Forms(HAND, "RIGHT", vector=True, frames=True),
    "TO": Forms("_to(rt, me, {})", "TO"),
    "FROM": Forms("_from(rt, me, {})", "FROM"),
    "MINUS_VV": Forms(HAND, "VSUB", vector=True, frames=True),
    "MAX_DIRECTION": Forms(HAND, HAND),
    "FALSE": Forms("False", Const(0.0), frames=True),
    "TRUE": Forms("True", Const(1.0), frames=True),
    "IF_U": Forms(HAND, HAND, frames=True),
    "RAYDIST": Forms("_raydist(rt, me, {})", "RAYDIST", vector=True),
    "TURN": Forms("_turn({})", "TURN", frames=True),
    "RUNDIST": Forms("_rundist(rt, me, {}, {})", "RUNDIST", vector=True),
    "GAP": Forms("_gap(rt, me, {})", "GAP", vector=True),
    "TILE": Forms("_tile(rt, me, {})", "TILE"),
    "ALIGNED": Forms(HAND, "ALIGNED", frames=True),
    "NEAR": Forms("_near(rt, {}, {})", "NEAR"),
    "SEES": Forms("_sees(rt, {}, {})", "SEES"),
    "FLOAT": Forms(HAND, HAND),
    "TILE_VALUE": Forms(HAND, HAND),
    "TEMPLATE": Forms(HAND, HAND),
    "LOAD": Forms(HAND, HAND),
    "SEQ": Forms(HAND, HAND),
    "IF": Forms(HAND, HAND),
    "STORE": Forms(HAND, HAND),
    "FOR": Forms("_for({}, lambda: {})", HAND),
    "FOREACH": Forms(HAND, HAND),
    "NOT": Forms("(not {})", "NOT", frames=True),
    "AND": Forms("_and({}, {})", "AND", frames=True),
    "OR": Forms("_or({}, {})", "OR", frames=True),
    "EEQ_T": Forms("({} == {})", "EQ", frames=True),
    "EEQ_F": Forms("({} == {})", "EQ", frames=True),
    "COIN": Forms("rt.coin(me)", "COIN"),
    "CHANGE_TILE_TO": Forms("rt.change_tile(me, {})", "CHANGE_TILE"),
    "PLUS_FF": Forms("({} + {})", "ADD", vector=True, frames=True),
    "MINUS_FF": Forms("({} - {})", "SUB", vector=True, frames=True),
    "OPP_F": Forms("(-{})", "NEG", vector=True, frames=True),
    "DOTPRODUCT": Forms(HAND, "DOT", vector=True, frames=True),
    "UNIFORM": Forms("rt.uniform(me, {}, {})", "UNIFORM"),
    "AMOUNT": Forms("_amount(rt, {})", "AMOUNT"),
    "EQUIPPED": Forms(HAND, "EQUIPPED"),
    "HOLDER": Forms("_holder(rt, {})", "HOLDER"),
    "CLOSEST_T": Forms("_closest_t(rt, {}, {}, {})", "CLOSEST_T"),
    "CLOSEST": Forms(HAND, HAND),
    "BEAMCAST": Forms("_beamcast(rt, me, {})", "BEAMCAST"),
    "CREATE": Forms("rt.create({})", "CREATE"),
    "PLUS_VV": Forms(HAND, "VADD", vector=True, frames=True),
    "MULT_FV": Forms(HAND, "MULFV", vector=True, frames=True),
    "X2_V": Forms(HAND, "X2V", vector=True, frames=True),
    "RANDOM_DIRECTION": Forms("rt.random_direction(me)", "RANDDIR"),
    "GET_TEMPLATE": Forms("rt.template_of({})", "GETTPL"),
    "ALL": Forms("0", Const(0.0)),
    "ALL_VISIBLE": Forms("1", Const(1.0)),
    "PUTON": Forms("_put_on(rt, {}, {})", "PUTON"),
    "DAMAGE": Forms("_damage(rt, {}, {}, {})", "DAMAGE"),
    "DESTROY": Forms("_destroy(rt, {})", "DESTROY"),
    "DROP": Forms("rt.drop(me)", "DROP"),
    "THROW": Forms("_throw(rt, {}, {})", "THROW"),
    "REWARD": Forms("rt.reward({})", "REWARD"),
    "POSITION_FF": Forms("_position(rt, {}, {}, {})", "POSITION"),
    "POSITION_V": Forms("_position_v(rt, {}, {})", "POSITION"),
    "PAR": Forms("rt.rewrite_tiles({}, {})", "PAR"),
}

# the rules that draw from the state's generator (tests/test_forms.py: the
# rows whose scalar form calls it)
RANDOM_OPS = frozenset({"UNIFORM", "COIN", "RANDOM_DIRECTION"})


def impure(node: Node, res, bs: tuple = ()) -> bool:
    """Whether evaluating `node` (checked: `res` is dsl.typecheck.analyse's
    resolution, `bs` the binder types in scope) draws random numbers or has
    an effect. The slot a `=` writes is not evaluated."""
    kind, data, _ = res.get(node, bs)
    if kind != "rule":
        return False
    if data.effect or data.op in RANDOM_OPS:
        return True
    for k, a in enumerate(node.args):
        if data.op == "STORE" and k == 0:
            continue
        inner = bs + (data.binder_type,) if data.binder_arg == k else bs
        if impure(a, res, inner):
            return True
    return False


__all__ = ["FORMS", "HAND", "RANDOM_OPS", "Const", "Forms", "impure"]
