"""The grammar of the policy language, as data.

One row per construct: its name, return type, argument types, whether it binds
the lambda variable `#0` in its argument, and the game feature it needs (a
construct whose feature a game lacks is not part of that game's language).
The parser, printer, type checker, compiler, enumerator and sketcher all read
this table; the semantics of each row live in `dsl.compiler` and
`docs/dsl.md`. Game sensors and templates are added per game by
`dsl.signature.Signature`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from dsl.types import Type

A, B, F, V, O, T = (Type.ACTION, Type.BOOL, Type.FLOAT, Type.VECTOR,
                    Type.OBJECT, Type.TEMPLATE)

# Semantic constants (docs/dsl.md explains each).
DIRECTIONS = 16                                  # maxDirection samples
ALIGNED_DEGREES = 22.5                           # `aligned` and `goto` tolerance
# less a hair: a direction exactly 22.5 degrees off (maxDirection's neighbours of
# the facing) is aligned however the rounding of its cosine falls
ALIGNED_COS = math.cos(math.radians(ALIGNED_DEGREES)) - 1e-9
FAR = 1000.0                                     # distance to/from `none`
LAMBDA_VAR = "#0"
HOLE = "HOLE"


@dataclass(frozen=True)
class Rule:
    name: str
    ret: Type
    args: tuple[Type, ...] = ()
    binds: bool = False          # argument is a lambda body over #0
    requires: str | None = None  # game feature: tiles | templates | equipment
    doc: str = ""

    @property
    def arity(self) -> int:
        return len(self.args)

    @property
    def is_terminal(self) -> bool:
        return not self.args

    def arity_error(self, got: int) -> str:
        """The message for a use of this construct with `got` arguments."""
        want = " ".join(str(t) for t in self.args)
        return f"'{self.name}' takes {self.arity} argument(s) ({want}), got {got}"


RULES: tuple[Rule, ...] = (
    # actions
    Rule("go", A, (V,), doc="turn toward the vector while moving forward"),
    Rule("goto", A, (O,), doc="turn toward the object; move only once roughly facing it"),
    Rule("use", A, doc="press use while coasting straight ahead"),
    Rule("if", A, (B, A, A), doc="the first action if the condition holds, else the second"),
    # booleans
    Rule("not", B, (B,), doc="negation"),
    Rule("<", B, (F, F), doc="strictly less than"),
    Rule("==", B, (O, O), doc="the same object (none == none)"),
    Rule("aligned", B, (V, V), doc=f"the angle between the vectors is at most {ALIGNED_DEGREES} degrees"),
    Rule("tile", B, (V,), requires="tiles", doc="the tile at self + vector is still set (uncut, dirty)"),
    # floats
    Rule("2.5", F, doc="the constant 2.5"),
    Rule("x2", F, (F,), doc="twice the value"),
    Rule("*", F, (F, F), doc="product"),
    Rule("distance", F, (O, O), doc="centre-to-centre distance in metres; FAR if either is none"),
    Rule("alignment", F, (V, V), doc="cosine of the angle between the vectors"),
    Rule("gap", F, (V,), doc="how far a body as wide as self fits along the vector (3 rays)"),
    Rule("raydist", F, (V,), doc="distance along the vector to the first thing a ray hits"),
    Rule("rundist", F, (V, T), requires="templates",
         doc="distance along the vector to the first hit if it is of the template, else the ray range"),
    # objects
    Rule("self", O, doc="the character running the program"),
    Rule("none", O, doc="no object"),
    Rule("equipped", O, (O,), requires="equipment", doc="what the object holds, or none"),
    # vectors
    Rule(LAMBDA_VAR, V, doc="the direction under test inside maxDirection (unit vector)"),
    Rule("dir", V, (O,), doc="the object's facing (unit vector; zero for none)"),
    Rule("left", V, (V,), doc="rotated 90 degrees counter-clockwise"),
    Rule("right", V, (V,), doc="rotated 90 degrees clockwise"),
    Rule("to", V, (O,), doc="from self to the object, in metres (zero for none)"),
    Rule("from", V, (O,), doc="from the object to self, in metres (zero for none)"),
    Rule("-", V, (V, V), doc="difference"),
    Rule("maxDirection", V, (F,), binds=True,
         doc=f"of {DIRECTIONS} directions around self, the one maximising the lambda body"),
)

BY_NAME: dict[str, Rule] = {r.name: r for r in RULES}
FEATURES = frozenset(r.requires for r in RULES if r.requires)
# Constructs that cast rays; the compiler batches them.
RAY_RULES = frozenset({"gap", "raydist", "rundist"})
MOVEMENT_RULES = frozenset({"go", "goto"})
