"""The language's types (the original's TYPE enum, less FUNC/STRING/UNKNOWN)."""
from __future__ import annotations

import enum


class Type(enum.Enum):
    VOID = "void"          # a statement: effects, `seq` of statements, `=`
    BOOL = "bool"
    FLOAT = "float"
    VECTOR = "vector"
    OBJECT = "object"      # an object id; `none` is -1
    ACTION = "action"      # the original's TUPLE: (bnf, use, vx, vy)
    TEMPLATE = "template"  # a template index (`Cat`, `(getTemplate o)`)
    LIST = "list"          # `all` | `allVisible` (closest's third argument)
    TILE = "tile"          # a tile code ("E")
    # Grammar-table only (never a value's type): an argument of any type
    # (`seq`'s children, void `if` branches, `for`/`foreach` bodies), and the
    # variable name `=` assigns.
    ANY = "any"
    NAME = "name"

    def __str__(self) -> str:
        return self.value


# Spellings accepted in sensor declarations and HOLE annotations.
_SPELLINGS = {t.value: t for t in Type if t not in (Type.ANY, Type.NAME)}
_SPELLINGS["boolean"] = Type.BOOL
_SPELLINGS["tuple"] = Type.ACTION

# Types a sensor or `let` can have (Football's `(sensor a all)` is a list).
SENSOR_TYPES = (Type.BOOL, Type.FLOAT, Type.VECTOR, Type.OBJECT, Type.TEMPLATE,
                Type.LIST, Type.TILE)


def parse_type(text: str) -> Type | None:
    """The type named `text` ("vector", "bool", ...), or None."""
    return _SPELLINGS.get(text.strip().lower())
