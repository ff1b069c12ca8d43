"""The search grammar of one game: what the enumerator builds programs from.

The original's `Record.Grammar` (OP.cs), read from the DSL's table
(`dsl.grammar.RULES`; nothing of the table is copied here):

1. the core rows (group "core") in the table's order, which is the
   original's: `#0`, `use` (only where the player has an onUse), `go`,
   `goto`, `==`, `<`, `*`, `square`, `distance`, `alignment`, `constant`,
   `x2`, `self`, `none`, `dir`, `left`, `right`, `to`, `from`, `-`,
   `maxDirection`, `false`, `true`, `if`;
2. the player's `functions`, in the spec's order (a name's first row, as the
   original's `Record.dict` keeps the first row of an op);
3. one leaf per player sensor (the original's LOAD), in declared order,
   typed by the sensor's type;
4. one leaf per template other than the player (TEMPLATE), in index order.

Length 1 of the enumeration is the argument-less entries of this list, in
this order; longer expressions come from the others, in this order.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from dsl.grammar import BY_NAME, LAMBDA_VAR, RULES
from dsl.types import Type

OP, SENSOR, TEMPLATE = "op", "sensor", "template"


@dataclass(frozen=True)
class Entry:
    """One grammar entry: an operator row, a sensor or a template."""
    name: str                      # as the DSL writes it: "go", "#0", "cat", "Cat"
    kind: str                      # op | sensor | template
    ret: Type
    args: tuple[Type, ...] = ()
    binds: bool = False            # its argument is a lambda body over #0 (maxDirection)
    op: str = ""                   # the original's OP name (the DSL row's key), ops only

    @property
    def arity(self) -> int:
        return len(self.args)

    @property
    def key(self) -> str:
        """What antipattern rules compare: the name for operators; sensors and
        templates are marked so that no sensor name reads as an operator."""
        if self.kind == SENSOR:
            return "$" + self.name
        if self.kind == TEMPLATE:
            return "%" + self.name
        return self.name

    def signature(self) -> str:
        if not self.args:
            return f"{self.name}: {self.ret}"
        return f"({self.name} {' '.join(str(t) for t in self.args)}) -> {self.ret}"


@dataclass(frozen=True)
class SearchGrammar:
    """Everything the enumerator and the whole-policy filters need of a game."""
    entries: tuple[Entry, ...]
    goal: Type = Type.ACTION
    has_use: bool = False
    required: tuple[str, ...] = ()     # sensors every candidate must read
    patterns: tuple = ()               # the game's antipatterns (dsl Nodes)
    min_length: int = 1
    max_length: int | None = None
    game: str = ""

    def __post_init__(self):
        keys = [e.key for e in self.entries]
        dup = sorted({k for k in keys if keys.count(k) > 1})
        if dup:
            raise ValueError(f"search grammar: entries named twice: {', '.join(dup)}")

    @cached_property
    def index(self) -> dict[str, int]:
        """Entry key -> position."""
        return {e.key: i for i, e in enumerate(self.entries)}

    @cached_property
    def constants(self) -> tuple[int, ...]:
        return tuple(i for i, e in enumerate(self.entries) if not e.args)

    @cached_property
    def operators(self) -> tuple[int, ...]:
        return tuple(i for i, e in enumerate(self.entries) if e.args)

    @cached_property
    def types(self) -> tuple[Type, ...]:
        seen: dict = {}
        for e in self.entries:
            for t in (e.ret, *e.args):
                seen.setdefault(t, None)
        return tuple(seen)

    def key_of(self, node_op: str) -> str | None:
        """The entry key of a DSL node's operator (None: not in this grammar)."""
        for k in (node_op, "$" + node_op, "%" + node_op):
            if k in self.index:
                return k
        return None

    def lambda_types(self) -> frozenset:
        """Types through which a free #0 can still reach a binder's argument:
        the binders' argument types and, transitively, the argument types of
        the non-binding entries that give one of them."""
        out = {t for e in self.entries if e.binds for t in e.args}
        changed = True
        while changed:
            changed = False
            for e in self.entries:
                if e.args and not e.binds and e.ret in out:
                    for t in e.args:
                        if t not in out:
                            out.add(t)
                            changed = True
        return frozenset(out)

    def min_sizes(self) -> dict:
        """The smallest size of an expression of each type (absent: none)."""
        best = {e.ret: 1 for e in self.entries if not e.args}
        changed = True
        while changed:
            changed = False
            for e in self.entries:
                if e.args and all(t in best for t in e.args):
                    s = 1 + sum(best[t] for t in e.args)
                    if s < best.get(e.ret, 1 << 30):
                        best[e.ret] = s
                        changed = True
        return best

    def overheads(self) -> dict:
        """For each type, the fewest nodes a goal expression must add around an
        expression of that type to contain it (absent: it cannot)."""
        mins = self.min_sizes()
        inf = 1 << 30
        over = {self.goal: 0}
        changed = True
        while changed:
            changed = False
            for e in self.entries:
                if not e.args or e.ret not in over:
                    continue
                for i, t in enumerate(e.args):
                    rest = sum(mins.get(u, inf) for j, u in enumerate(e.args) if j != i)
                    o = over[e.ret] + 1 + rest
                    if o < over.get(t, inf):
                        over[t] = o
                        changed = True
        return over

    def describe(self) -> list[str]:
        """One line per entry, in grammar order."""
        return [f"{i:2d}  {e.kind:8s} {e.signature()}" for i, e in enumerate(self.entries)]


def _op_entry(rule) -> Entry:
    return Entry(rule.name, OP, rule.ret, tuple(rule.args), rule.binds is not None, rule.op)


def core_entries(has_use: bool) -> list[Entry]:
    """The core rows in table order; `use` only where the player has an onUse."""
    out = []
    for r in RULES:
        if r.group != "core":
            continue
        if r.requires == "use" and not has_use:
            continue
        out.append(_op_entry(r))
    return out


def function_entry(name: str, game: str = "") -> Entry:
    rule = BY_NAME.get(name)
    if rule is None or name.startswith("<"):
        raise ValueError(f"{game or 'game'}: functions: '{name}' is no construct of the DSL")
    if rule.effect:
        raise ValueError(f"{game or 'game'}: functions: '{name}' has an effect; policies cannot use it")
    return _op_entry(rule)


def build_grammar(*, has_use: bool, functions=(), sensors=(), templates=(), required=(), patterns=(),
                  min_length: int = 1, max_length: int | None = None, game: str = "") -> SearchGrammar:
    """A search grammar from its parts: `sensors` as (name, type) pairs,
    `templates` the names of the templates other than the player."""
    entries = core_entries(has_use)
    core = {e.name for e in entries}
    for name in functions:
        if name in core:
            continue                  # a core row listed again adds nothing
        entries.append(function_entry(name, game))
    entries += [Entry(name, SENSOR, t) for name, t in sensors]
    entries += [Entry(name, TEMPLATE, Type.TEMPLATE) for name in templates]
    return SearchGrammar(tuple(entries), Type.ACTION, has_use, tuple(required), tuple(patterns),
                         min_length, max_length, game)


def search_grammar(spec) -> SearchGrammar:
    """The grammar the search enumerates for a GameSpec."""
    me = spec.player_template
    search = dict(spec.search or {})
    return build_grammar(
        has_use=spec.has_use,
        functions=me.functions,
        sensors=[(s.name, s.type) for s in me.sensors],
        templates=[t for t in spec.template_names if t != spec.player],
        required=tuple(me.required),
        patterns=tuple(me.patterns),
        min_length=int(search.get("min_length", 1) or 1),
        max_length=search.get("max_length"),
        game=spec.name,
    )


__all__ = ["Entry", "LAMBDA_VAR", "OP", "SENSOR", "SearchGrammar", "TEMPLATE", "build_grammar",
           "core_entries", "function_entry", "search_grammar"]
