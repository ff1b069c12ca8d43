"""What a compiled program needs from whatever simulates the world.

The language (`dsl`) knows no game: a compiled program (a policy, a sensor,
an NPC script, an event handler, a setup line) is a function
`fn(rt: Runtime, me: int, binders: tuple = ()) -> value` that reads and
changes the world only through the `Runtime` below. The engine
(`beyond_grid`) implements it over its numpy state and pybullet world; the
tests implement it over a toy world.

Conventions:
* objects are ints (slot indices in the state); `NONE` (-1) is the DSL's
  `none`; templates are ints (their index in the game's template list);
* vectors are `(x, y)` pairs of floats in world units (tiles); where a
  method says "arrays", `ux`/`uy` may also be equal-length float64 numpy
  arrays of any length (every ray of one `maxDirection` body in one call:
  32 for `raydist`, 96 for `gap`, 128 for both, ...), and the result is then
  an array of the same length;
* a tile code is a one-character string ("E", "G", "A", ...);
* randomness is the engine's (the original's PCG32, one generator per
  episode drawn in the original's order), never Python's `random`.

The semantics of every construct live in `dsl.compiler` and docs/dsl.md;
this protocol holds only geometry, state access, effects and randomness, so
the same construct means the same thing in every world.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, Protocol

NONE = -1

# An action value: (bnf, use, vx, vy). bnf: -1 back, 0 turn/stand, 1 forward.
# PASS (turn toward a zero vector) does nothing.
Action = tuple[int, bool, float, float]
PASS: Action = (0, False, 0.0, 0.0)


class Runtime(Protocol):
    width: float            # arena size (W, H); the arena is centred on the origin
    height: float

    # --- objects ----------------------------------------------------------
    def objects(self) -> Iterable[int]:
        """Every existing object, in index order."""
    def objects_of(self, template: int) -> Sequence[int]:
        """Every existing object of the template, in index order (what
        `objects()` gives, filtered; `closest`, `rundist`, `foreach` and
        `amount` scan only these)."""
    def template_of(self, o: int) -> int:
        """o's template index; -1 for NONE."""
    def pos(self, o: int) -> tuple[float, float]:
        """o's centre."""
    def heading(self, o: int) -> tuple[float, float]:
        """o's facing, a unit vector."""
    def radius(self, o: int) -> float:
        """o's 2-D radius, (size_x + size_y) / 4 (the original's AverageRadius2D)."""
    def speed(self, o: int) -> float:
        """o's template speed multiplier (1.0 = 0.04 units a frame)."""
    def equipped(self, o: int) -> int:
        """What o holds, or NONE."""
    def holder(self, o: int) -> int:
        """Who holds o, or NONE."""
    def body_gap(self, a: int, b: int) -> float:
        """Surface-to-surface 2-D gap between two existing objects by shape
        (circle-circle, box-box Chebyshev, circle-box clamped point): the
        original's BodyDistance2D, before the DSL's -0.01."""

    # --- storage: a template's sensors and `let` variables ------------------
    def load(self, o: int, slot: int) -> Any:
        """o's storage slot (the slot numbers come from `dsl.Env`)."""
    def store(self, o: int, slot: int, value: Any) -> None:
        """Set o's storage slot."""

    # --- rays (swept discs) -----------------------------------------------
    def sweep(self, o: int, ux, uy, target: int = NONE, target_template: int = -1):
        """How far o's disc (its radius, from its centre) sweeps along the
        unit direction (ux, uy) before it touches: the arena edge (the bounds
        shrunk by the radius; 1e6 when the sweep never leaves them, 0 when the
        centre is already outside), a solid tile (the original's rules), an
        object whose template blocks vision, `target`, or an object of
        `target_template`. Arrays."""
    def beamcast(self, o: int, ux: float, uy: float) -> int:
        """The first object (other than o and what o holds) that o's disc
        sweeping along the unit (ux, uy) touches; walls and tiles ignored;
        NONE if none."""
    def sees(self, a: int, b: int) -> bool:
        """Whether a sees b: within hearing radius or contact, or inside a's
        vision cone with a's disc sweeping from a to b unblocked."""
    def line_of_sight(self, a: int, b: int) -> bool:
        """The DSL's `sees` (the original's SEES op, which differs from the
        `sees` above used by `allVisible`): b lies in a's vision cone
        (dot(heading, unit(b - a)) >= the template's visionCos; -1 for every
        template of the 14 games, so always), and a's disc sweeping from a's
        centre along unit(b - a) touches b before anything `sweep` stops at
        (walls, solid tiles, vision-blocking objects): the original's
        `BodyHit2D(a, v, target=b).o == b`. No hearing-radius or contact
        shortcut. a and b are existing objects, a != b."""

    # --- tiles --------------------------------------------------------------
    def surface(self, x: float, y: float) -> str:
        """The surface-layer tile code under the point, "" outside the grid."""
    def change_tile(self, o: int, code: str) -> bool:
        """Set the surface tile under o's centre to `code`; whether it changed."""
    def rewrite_tiles(self, old: str, new: str) -> None:
        """Every surface tile `old` becomes `new` (the run-time `par`)."""

    # --- effects ------------------------------------------------------------
    def reward(self, amount: float) -> None: ...
    def create(self, template: int) -> int:
        """A new object of the template, on a random free tile (the original's
        RandomPosition), facing a random way; returns it."""
    def destroy(self, o: int) -> None:
        """Queue o's destruction (applied at the end of the frame)."""
    def set_position(self, o: int, x: float, y: float) -> None: ...
    def put_on(self, item: int, holder: int) -> None:
        """holder picks item up, if holder's hands are empty."""
    def throw(self, o: int, ux: float, uy: float) -> None:
        """o throws what it holds along (ux, uy) (and is stunned)."""
    def drop(self, o: int) -> None:
        """o lets go of what it holds."""
    def damage(self, o: int, amount: float, source: int) -> None: ...

    # --- randomness (the world's generator, in call order; `me` is the caller) --
    def uniform(self, me: int, lo: float, hi: float) -> float: ...
    def coin(self, me: int) -> bool: ...
    def random_direction(self, me: int) -> tuple[float, float]:
        """A uniformly random unit vector."""
