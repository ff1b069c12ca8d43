"""What a game adds to the language: typed sensors, templates, features."""
from __future__ import annotations

from dataclasses import dataclass, field

from dsl.errors import DslError
from dsl.grammar import BY_NAME, FEATURES, HOLE, Rule, RULES
from dsl.types import SENSOR_TYPES, Type, parse_type


@dataclass(frozen=True)
class Signature:
    """The names a game's programs may use beyond the core grammar.

    sensors: name -> type (`goal: object`, `empty: bool`);
    templates: the object templates `rundist` may name;
    features: which optional constructs exist in this game (tiles, equipment;
    templates is implied by a non-empty template list).
    """

    sensors: dict[str, Type] = field(default_factory=dict)
    templates: tuple[str, ...] = ()
    features: frozenset[str] = frozenset()

    def __post_init__(self):
        feats = set(self.features)
        unknown = feats - FEATURES
        if unknown:
            raise DslError(f"unknown feature(s) {sorted(unknown)} (known: {sorted(FEATURES)})",
                           origin="signature")
        if self.templates:
            feats.add("templates")
        object.__setattr__(self, "features", frozenset(feats))
        object.__setattr__(self, "templates", tuple(self.templates))
        for name, t in self.sensors.items():
            if name in BY_NAME or name == HOLE or name.startswith("#") or not name.isidentifier():
                raise DslError(f"sensor name '{name}' is not usable (reserved or not an identifier)",
                               origin="signature")
            if t not in SENSOR_TYPES:
                raise DslError(f"sensor '{name}' has type {t}, which no construct consumes "
                               f"(sensor types: {', '.join(map(str, SENSOR_TYPES))})",
                               origin="signature")
        for name in self.templates:
            # A template may share a sensor's name (`cheese` the nearest cheese,
            # `cheese` the template): templates only stand as rundist's 2nd argument.
            if name in BY_NAME or not name.isidentifier():
                raise DslError(f"template name '{name}' clashes with a construct",
                               origin="signature")

    @classmethod
    def from_strings(cls, sensors: dict[str, str] | list[str] = (), templates=(), features=()):
        """From `{"goal": "object"}` or `["goal:object"]` spellings."""
        if not isinstance(sensors, dict):
            pairs = {}
            for item in sensors:
                name, sep, tname = item.partition(":")
                if not sep:
                    raise DslError(f"sensor '{item}' needs a type, as in goal:object", origin="signature")
                pairs[name.strip()] = tname
            sensors = pairs
        typed = {}
        for name, tname in sensors.items():
            t = parse_type(tname)
            if t is None:
                raise DslError(f"sensor '{name}': unknown type '{tname}'", origin="signature")
            typed[name] = t
        return cls(typed, tuple(templates), frozenset(features))

    def rules(self) -> tuple[Rule, ...]:
        """The core constructs available in this game."""
        return tuple(r for r in RULES if self.has(r))

    def has(self, rule: Rule) -> bool:
        return rule.requires is None or rule.requires in self.features


__all__ = ["Signature"]
