"""The policy language's types (paper section 4)."""
from __future__ import annotations

import enum


class Type(enum.Enum):
    VOID = "void"
    BOOL = "bool"
    FLOAT = "float"
    VECTOR = "vector"
    OBJECT = "object"
    ACTION = "action"
    LIST = "list"
    TILE = "tile"
    # Not a value type: the kind of the names a game declares as templates
    # (the second argument of `rundist`).
    TEMPLATE = "template"

    def __str__(self) -> str:
        return self.value


# Spellings accepted in sensor declarations and HOLE annotations.
_SPELLINGS = {t.value: t for t in Type}
_SPELLINGS["boolean"] = Type.BOOL

# Types a value can have at run time and that some construct consumes, so a
# game may declare a sensor of them. The paper also lists void, list and tile;
# no construct of its grammar produces or consumes values of those.
SENSOR_TYPES = (Type.BOOL, Type.FLOAT, Type.VECTOR, Type.OBJECT)


def parse_type(text: str) -> Type | None:
    """The type named `text` ("vector", "bool", ...), or None."""
    return _SPELLINGS.get(text.strip().lower())
