"""What a program may refer to: the `Env` the checker and compiler read."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from dsl.types import Type


@dataclass(frozen=True, eq=False)
class Env:
    """The context of one program.

    names:     the running template's sensor and `let` names -> (storage slot, type)
    templates: every template of the game, by index (for `Cat`, `(Cat x)`, `rundist`)
    binders:   the binder types in scope at the root (`#0` .. ): () for policies,
               sensors and setup lines; (Type.OBJECT,) for an onCollision handler
    effects:   whether effect constructs (`reward`, `create`, `=`, ...) are allowed
               (False for policies)
    tiles:     whether the game has a tile layer (`tile`, `changeTileTo`, `par`)
    holes:     whether `HOLE:type` nodes are allowed (sketches; never compiled)
    """
    names: Mapping[str, tuple[int, Type]] = field(default_factory=dict)
    templates: tuple[str, ...] = ()
    binders: tuple[Type, ...] = ()
    effects: bool = False
    tiles: bool = False
    holes: bool = False
    # derived in __post_init__ (not fields: not compared, not passed to __init__)
    key: tuple = field(init=False, repr=False, compare=False)
    _template_index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "names", dict(self.names))
        object.__setattr__(self, "templates", tuple(self.templates))
        object.__setattr__(self, "binders", tuple(self.binders))
        index = {name: i for i, name in enumerate(self.templates)}
        object.__setattr__(self, "_template_index", index)
        key = (tuple(sorted((n, tuple(v)) for n, v in self.names.items())), self.templates,
               self.binders, bool(self.effects), bool(self.tiles), bool(self.holes))
        object.__setattr__(self, "key", key)

    def __eq__(self, other) -> bool:
        return isinstance(other, Env) and self.key == other.key

    def __hash__(self) -> int:
        return hash(self.key)

    def template_index(self, name: str) -> int | None:
        """The template's index, or None if the game has no such template."""
        return self._template_index.get(name)

    def replace(self, **changes: Any) -> Env:
        """A copy with some fields changed."""
        fields: dict[str, Any] = dict(names=self.names, templates=self.templates, binders=self.binders,
                      effects=self.effects, tiles=self.tiles, holes=self.holes)
        fields.update(changes)
        return Env(**fields)

    def with_binders(self, *types: Type) -> Env:
        return self.replace(binders=self.binders + tuple(types))
