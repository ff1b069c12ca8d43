"""The language, as data: one row per construct (the original's OP.cs
`Record` library, restricted to what the 14 games and the search use).

A row's *group* says where it may appear:

* ``core``: the original's search core, in `Record.Grammar`'s order
  (`#0`, `use`, `go`, `goto`, `==`, `<`, `*`, `square`, `distance`,
  `alignment`, `constant`, `x2`, `self`, `none`, `dir`, `left`, `right`,
  `to`, `from`, `-`, `maxDirection`, `false`, `true`, `if`); `use` only
  where the player has an onUse (``requires="use"``, the search's business,
  not the checker's);
* ``function``: added to the search only where the game's ``functions``
  lists it (any non-effect row may be listed; these are the ones the games
  and the antipatterns know);
* ``script``: never enumerated; allowed in scripts, and in hand-written
  policies unless it has an effect.

Rows are overloaded by argument types (``==`` on objects, templates and
floats; ``-`` on vectors and floats, ...): ``op`` (the original's OP name)
is each row's unique key. ``binds = (k, T)``: argument k is evaluated with
one more binder of type T (absolute de Bruijn levels: the new binder is
``#n`` where n is the number of binders already in scope). Sugar (bare
``dir``/``left``/``right``/``equipped``, ``!=``, ``-=``, ``(Cat x)``,
else-if chains, n-ary ``and``/``or``) is desugared by the parser and has no
row (``SUGAR`` lists it). The meaning of every row is in `dsl.compiler` and
docs/dsl.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from dsl.types import Type

A, B, F, V, O, T, L, TL, VOID, ANY, NAME = (
    Type.ACTION, Type.BOOL, Type.FLOAT, Type.VECTOR, Type.OBJECT, Type.TEMPLATE,
    Type.LIST, Type.TILE, Type.VOID, Type.ANY, Type.NAME)

# --- the original's numbers (Settings, Game) --------------------------------
CONSTANT = 2.5                       # Game.constant
NUM_RAYS = 32                        # maxDirection samples
DIRECTION_STEP = 0.5 * 2 * math.pi / NUM_RAYS   # MAX_DIRECTION_ZONE * tau / NUM_RAYS = pi/32
# maxDirection's directions in the original's evaluation order (ties keep the
# first): 0, +1, -1, +2, -2, ..., +15, -15, +16 steps of DIRECTION_STEP
DIRECTION_ORDER = (0, *(s * k for k in range(1, NUM_RAYS // 2) for s in (1, -1)), NUM_RAYS // 2)
GAP_ANGLE = 2 * math.pi / (4 * NUM_RAYS)        # gap's side rays: +-2pi/128
NEAR_DISTANCE = 0.01                 # contact: body gap <= 0.01; distance subtracts it
MOVE_PER_FRAME = 0.04                # Settings.SPEED (times the template speed)
TURN_PER_FRAME = 0.05                # Settings.ROTSPEED (times the template speed)
TURN_RADIUS = MOVE_PER_FRAME / TURN_PER_FRAME   # 0.8, goto's CanReach
ALIGNMENT_POWER = 0.25
MAX_DIRECTION_START = -1e6           # maxDirection's running max starts here
CLOSEST_START = 1000.0               # closest's running min starts here
ZERO_SQ = 1e-6                       # |v|^2 below this: raydist/gap/rundist give -1
COINCIDENT = 0.01                    # to/from of an object closer than this

LAMBDA_VAR = "#0"
HOLE = "HOLE"
NUMBER = "<number>"                  # the rows of literals and names (their
TILE_CODE = "<tile-code>"            # Node ops are the literal text itself)
TEMPLATE_NAME = "<template>"
STORAGE_NAME = "<name>"


@dataclass(frozen=True)
class Rule:
    name: str                          # surface name: "==", "maxDirection", "#0"
    ret: Type
    args: tuple[Type, ...] = ()
    group: str = "script"              # "core" | "function" | "script"
    op: str = ""                       # the original's OP name; unique per row
    binds: tuple[int, Type] | None = None   # (argument index, binder type)
    variadic: bool = False             # the last argument type repeats (seq)
    min_args: int | None = None        # fewer arguments allowed (if without else)
    effect: bool = False               # changes the world: refused in policies
    requires: str | None = None        # "tiles" (Env.tiles) | "use" (search only)
    doc: str = ""

    @property
    def arity(self) -> int:
        return len(self.args)

    @property
    def least(self) -> int:
        """The fewest arguments the row takes."""
        return self.arity if self.min_args is None else self.min_args

    @property
    def is_terminal(self) -> bool:
        return not self.args

    @property
    def binder_arg(self) -> int | None:
        return None if self.binds is None else self.binds[0]

    @property
    def binder_type(self) -> Type | None:
        return None if self.binds is None else self.binds[1]

    @property
    def key(self) -> str:
        return self.op

    def accepts(self, n: int) -> bool:
        """Whether the row takes `n` arguments."""
        if self.variadic:
            return n >= self.least
        return self.least <= n <= self.arity

    def signature(self) -> str:
        parts = " ".join(str(t) for t in self.args)
        if self.variadic:
            parts += " ..."
        return f"({self.name} {parts})" if self.args else self.name

    def arity_error(self, got: int) -> str:
        """The message for a use of this construct with `got` arguments."""
        want = " ".join(str(t) for t in self.args)
        if self.variadic:
            count = f"at least {self.least}"
        elif self.least != self.arity:
            count = f"{self.least} to {self.arity}"
        else:
            count = str(self.arity)
        return f"'{self.name}' takes {count} argument(s) ({want}), got {got}"


def _r(name, ret, args=(), group="script", op="", **kw) -> Rule:
    return Rule(name, ret, tuple(args), group, op or name.upper(), **kw)


RULES: tuple[Rule, ...] = (
    # ---- core, in Record.Grammar's order -----------------------------------
    _r("#0", V, (), "core", "DBVAR",
       doc="the innermost binder in the search (maxDirection's direction); "
           "in general #k is the k-th binder from the outermost"),
    _r("use", A, (), "core", "USE", requires="use",
       doc="a use action (triggers onUse) whose vector is the current heading: no turn, no move"),
    _r("go", A, (V,), "core", "GO",
       doc="turn toward v and move forward; exactly zero v: PASS"),
    _r("goto", A, (O,), "core", "GOTO",
       doc="turn toward the object; move only if it is outside both turning circles; none: PASS"),
    _r("==", B, (O, O), "core", "EEQ_O", doc="the same object (none == none)"),
    _r("<", B, (F, F), "core", "LESS", doc="strictly less; NaN: false"),
    _r("*", F, (F, F), "core", "MULT_FF", doc="product"),
    _r("square", F, (F,), "core", "SQUARE", doc="x*x"),
    _r("distance", F, (O, O), "core", "DISTANCE_OO",
       doc="surface-to-surface 2-D gap minus 0.01; W+H if either is none"),
    _r("alignment", F, (V, V), "core", "ALIGNMENT_VV",
       doc="((1 + n(a).n(b))/2)^0.25; NaN if either is zero"),
    _r("constant", F, (), "core", "CONSTANT", doc="2.5"),
    _r("x2", F, (F,), "core", "X2_F", doc="2x"),
    _r("self", O, (), "core", "SELF", doc="the object running the program"),
    _r("none", O, (), "core", "NONE", doc="no object (-1)"),
    _r("dir", V, (O,), "core", "DIR", doc="the object's heading (unit); zero for none"),
    _r("left", V, (V,), "core", "LEFT", doc="(-y, x): 90 degrees counter-clockwise, same length"),
    _r("right", V, (V,), "core", "RIGHT", doc="(y, -x): 90 degrees clockwise, same length"),
    _r("to", V, (O,), "core", "TO",
       doc="unit vector from self to the object; zero for none, the held item, or closer than 0.01"),
    _r("from", V, (O,), "core", "FROM",
       doc="unit vector from the object to self; zero for none or the held item; "
           "self's heading when closer than 0.01"),
    _r("-", V, (V, V), "core", "MINUS_VV", doc="a - b"),
    _r("maxDirection", V, (F,), "core", "MAX_DIRECTION", binds=(0, V),
       doc="of 32 directions around the heading (0, +d, -d, ..., +15d, -15d, +16d; d = pi/32), "
           "the first maximising the body, scaled by the maximum; zero if none beats -1e6"),
    _r("false", B, (), "core", "FALSE"),
    _r("true", B, (), "core", "TRUE"),
    _r("if", A, (B, A, A), "core", "IF_U", min_args=2,
       doc="lazy: the taken branch's action; no else: PASS"),
    # ---- functions (a game's `functions` adds them to its search) ----------
    _r("raydist", F, (V,), "function", "RAYDIST",
       doc="how far self's disc sweeps along v (walls, solid tiles, vision blockers); -1 for |v|^2 < 1e-6"),
    _r("turn", A, (V,), "function", "TURN", doc="turn toward v without moving"),
    _r("rundist", F, (V, T), "function", "RUNDIST",
       doc="how far self can run along v before a T running at its own speed could "
           "intercept it, capped by raydist and the arena's inscribed circle; 0 in contact"),
    _r("gap", F, (V,), "function", "GAP",
       doc="max |raydist(v) - raydist(v rotated +-2pi/128)|: an opening's edge; -1 for zero v"),
    _r("tile", B, (V,), "function", "TILE", requires="tiles",
       doc="the surface tile at self + v (not normalised) is in the grid and is 'E'"),
    _r("aligned", B, (V, V), "function", "ALIGNED", doc="dot(a, b) > 0"),
    _r("near", B, (O, O), "function", "NEAR", doc="in contact: body gap <= 0.01; false for none"),
    _r("sees", B, (O, O), "function", "SEES",
       doc="b in a's vision cone and a's disc sweeping toward b touches b first; false for none"),
    # ---- script-only rows -----------------------------------------------------
    # literals and names
    _r(NUMBER, F, (), op="FLOAT", doc="a numeric literal: 3, -13.8, 1e-3"),
    _r(TILE_CODE, TL, (), op="TILE_VALUE", doc='a one-character tile code in quotes: "E"'),
    _r(TEMPLATE_NAME, T, (), op="TEMPLATE", doc="a template's name (its index)"),
    _r(STORAGE_NAME, ANY, (), op="LOAD", doc="a sensor or let of the running object"),
    # statements and control
    _r("seq", ANY, (ANY,), op="SEQ", variadic=True, min_args=1,
       doc="evaluate in order; the value of the last"),
    _r("if", VOID, (B, ANY, ANY), op="IF", min_args=2,
       doc="lazy statement if: the taken branch's effects"),
    _r("=", VOID, (NAME, ANY), op="STORE", effect=True, doc="set a sensor/let slot of the running object"),
    _r("for", VOID, (F, ANY), op="FOR", doc="run the body n times (n a count)"),
    _r("foreach", VOID, (T, ANY), op="FOREACH", binds=(1, O),
       doc="run the body for every object of the template, in index order, bound to the new binder"),
    # booleans
    _r("not", B, (B,), op="NOT"),
    _r("and", B, (B, B), op="AND", doc="both (both sides evaluated, as the original)"),
    _r("or", B, (B, B), op="OR", doc="either (both sides evaluated, as the original)"),
    _r("==", B, (T, T), op="EEQ_T", doc="the same template"),
    _r("==", B, (F, F), op="EEQ_F", doc="exactly equal floats (NaN: false)"),
    _r("coin", B, (), op="COIN", doc="a fair random bool"),
    _r("changeTileTo", B, (TL,), op="CHANGE_TILE_TO", effect=True, requires="tiles",
       doc="set the surface tile under self; whether it changed"),
    # floats
    _r("+", F, (F, F), op="PLUS_FF"),
    _r("-", F, (F, F), op="MINUS_FF"),
    _r("-", F, (F,), op="OPP_F", doc="negation"),
    _r("dotproduct", F, (V, V), op="DOTPRODUCT"),
    _r("uniform", F, (F, F), op="UNIFORM", doc="lo + (hi - lo) * a random [0, 1)"),
    _r("amount", F, (T,), op="AMOUNT", doc="how many objects of the template exist"),
    # objects
    _r("equipped", O, (O,), op="EQUIPPED", doc="what the object holds, or none"),
    _r("holder", O, (O,), op="HOLDER", doc="who holds the object, or none"),
    _r("closest", O, (O, T, L), op="CLOSEST_T",
       doc="the nearest (body gap, strict < from 1000, ties to the lowest index) non-held "
           "object of the template other than the origin; allVisible: only those the origin sees"),
    _r("closest", O, (O, B, L), op="CLOSEST", binds=(1, O),
       doc="the nearest non-held object other than the origin satisfying the predicate "
           "(the new binder is the candidate)"),
    _r("beamcast", O, (V,), op="BEAMCAST",
       doc="the first object self's disc sweeping along v touches (walls ignored)"),
    _r("create", O, (T,), op="CREATE", effect=True,
       doc="a new object of the template on a random free tile; returns it"),
    # vectors
    _r("+", V, (V, V), op="PLUS_VV"),
    _r("*", V, (F, V), op="MULT_FV"),
    _r("x2", V, (V,), op="X2_V"),
    _r("randomDirection", V, (), op="RANDOM_DIRECTION", doc="a uniformly random unit vector"),
    # templates and lists
    _r("getTemplate", T, (O,), op="GET_TEMPLATE", doc="the object's template; nothing (-1) for none"),
    _r("all", L, (), op="ALL"),
    _r("allVisible", L, (), op="ALL_VISIBLE"),
    # effects
    _r("putOn", VOID, (O, O), op="PUTON", effect=True, doc="the second picks the first up"),
    _r("damage", VOID, (O, F, O), op="DAMAGE", effect=True,
       doc="target loses hp; destroyed (queued) at hp <= 0"),
    _r("destroy", VOID, (O,), op="DESTROY", effect=True, doc="queue the destruction (none: nothing)"),
    _r("drop", VOID, (), op="DROP", effect=True, doc="self lets go of what it holds"),
    _r("throw", VOID, (O, V), op="THROW", effect=True, doc="the object throws what it holds along v"),
    _r("reward", VOID, (F,), op="REWARD", effect=True, doc="add to the score"),
    _r("position", VOID, (O, F, F), op="POSITION_FF", effect=True, doc="move the object to (x, y)"),
    _r("position", VOID, (O, V), op="POSITION_V", effect=True, doc="move the object to v"),
    _r("par", VOID, (TL, TL), op="PAR", effect=True, requires="tiles",
       doc="every surface tile of the first code becomes the second"),
)

BY_OP: dict[str, Rule] = {r.op: r for r in RULES}
assert len(BY_OP) == len(RULES), "duplicate op"
OVERLOADS: dict[str, tuple[Rule, ...]] = {}
for _rule in RULES:
    OVERLOADS[_rule.name] = OVERLOADS.get(_rule.name, ()) + (_rule,)
# A name's first row (the original's Record.dict keeps the first of an OP).
BY_NAME: dict[str, Rule] = {name: rows[0] for name, rows in OVERLOADS.items()}
CORE: tuple[Rule, ...] = tuple(r for r in RULES if r.group == "core")
FUNCTIONS: tuple[Rule, ...] = tuple(r for r in RULES if r.group == "function")
KEYWORDS = frozenset(n for n in OVERLOADS if n not in (NUMBER, TILE_CODE, TEMPLATE_NAME, STORAGE_NAME))
EFFECTS = frozenset(r.name for r in RULES if r.effect)
FEATURES = frozenset(r.requires for r in RULES if r.requires)

# Sugar the parser rewrites (so `size` counts the original's nodes).
SUGAR: dict[str, str] = {
    "dir": "bare `dir` or `(dir)` is `(dir self)`",
    "left": "bare `left` or `(left)` is `(left (dir self))`",
    "right": "bare `right` or `(right)` is `(right (dir self))`",
    "equipped": "bare `equipped` or `(equipped)` is `(equipped self)`",
    "!=": "`(!= a b)` is `(not (== a b))`",
    "-=": "`(-= x v)` is `(= x (- x v))`",
    "+=": "`(+= x v)` is `(= x (+ x v))`",
    "and": "`(and a)` is `a`; `(and a b c ...)` is `(and a (and b c ...))`",
    "or": "`(or a)` is `a`; `(or a b c ...)` is `(or a (or b c ...))`",
    "seq": "`(seq a)` is `a`",
    "if": "`(if c1 a1 c2 a2 ... [e])` is `(if c1 a1 (if c2 a2 ... [e]))`",
    "Template": "`(Cat x)` (a template name in head position) is `(== Cat (getTemplate x))`",
}

# Constructs that cast rays (the compiler batches them over maxDirection).
RAY_RULES = frozenset({"gap", "raydist", "rundist"})
MOVEMENT_RULES = frozenset({"go", "goto"})
