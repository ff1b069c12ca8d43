"""The interface between a compiled policy and whatever simulates the world.

A *Perception* is what one character sees in one frame. The engine
(`beyond_grid.perception`) implements it over pybullet; `dsl.toyworld`
implements it over circles and boxes in numpy, for tests. Object handles are
opaque hashables; `None` is the DSL's `none`. Vectors are `(x, y)` pairs in
world coordinates (metres).

Rays are requested in batches: lists of ray requests `(key, kind, ux, uy)`
(`kind` RAY or GAP; `ux`, `uy` floats or equal-length numpy arrays of unit
directions from the character's position), answered with
`{key: (distance, template_index)}` (template_index -1 for anything that is
not an instance of one of the game's templates). A compiled policy comes in
two forms: a plain function `policy(P) -> Action` that calls `P.cast` itself,
and, when it casts rays, a generator that yields its requests instead, which
the engine drives for many characters at once so that the rays of every
character in a frame share one batched query (`decide` drives one).

An action is `(tx, ty, forward, use)`: the unit target direction and the two
buttons (paper section 3.1).
"""
from __future__ import annotations

from typing import Any, Callable, Hashable, Protocol

RAY = 0   # one ray along the direction
GAP = 1   # three parallel rays, centre and both sides of the body: their minimum

Action = tuple[float, float, bool, bool]
RayRequest = tuple[int, int, Any, Any]


class Perception(Protocol):
    pos: tuple[float, float]         # own centre
    facing: tuple[float, float]      # own unit facing
    me: Hashable                     # own handle (the DSL's `self`)
    radius: float                    # own body radius, for GAP rays
    ray_range: float                 # what a ray that hits nothing reports

    def obj(self, name: str) -> Hashable | None: ...
    def val(self, name: str) -> bool | float: ...
    def vec(self, name: str) -> tuple[float, float]: ...
    def where(self, h: Hashable) -> tuple[float, float]: ...
    def heading(self, h: Hashable) -> tuple[float, float]: ...
    def equipped(self, h: Hashable) -> Hashable | None: ...
    def tile(self, x: float, y: float) -> bool: ...
    def cast(self, requests: list[RayRequest]) -> dict[int, tuple[Any, Any]]: ...


def decide(rounds: Callable, P: Perception) -> Action:
    """Run the generator form of a compiled policy for one frame, answering
    its ray requests from `P.cast`."""
    gen = rounds(P)
    try:
        requests = next(gen)
        while True:
            requests = gen.send(P.cast(requests))
    except StopIteration as stop:
        return stop.value
