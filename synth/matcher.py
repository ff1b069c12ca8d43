"""Applies the antipatterns (`synth.antipatterns`) and the game's patterns to
each node the enumerator builds, and counts what each removed.

Order, as the original's `IsGood`: the game's patterns first (a node
structurally equal to one; checked only while the node is no longer than the
longest pattern, which with bottom-up building covers every subexpression),
then the general rules, then the node operator's rules in list order. A node
removed by several rules is credited to the first.
"""
from __future__ import annotations

from dsl.syntax import to_text
from synth.antipatterns import ANTIPATTERNS, OURS

PATTERNS = "patterns"          # the name that switches the game's patterns off


def _tree(node, grammar):
    """A pattern as nested (entry key, children), or None if it uses anything
    outside the grammar (then nothing can equal it)."""
    key = grammar.key_of(node.op)
    if key is None:
        return None
    kids = []
    for a in node.args:
        t = _tree(a, grammar)
        if t is None:
            return None
        kids.append(t)
    if len(kids) != grammar.entries[grammar.index[key]].arity:
        return None
    return key, tuple(kids)


def _size(tree) -> int:
    return 1 + sum(_size(t) for t in tree[1])


class Matcher:
    """The rules in force for one enumeration of `grammar`.

    `disabled` names rules to switch off (`patterns` for the game's
    patterns); `ours=False` switches every "ours" rule off; `enabled=False`
    switches off everything that can be (only the scoping rule stays).
    """

    def __init__(self, grammar, antipatterns=ANTIPATTERNS, disabled=(), ours: bool = True,
                 enabled: bool = True):
        rules = list(antipatterns)
        names = [r.name for r in rules]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate antipattern names: {', '.join(dup)}")
        disabled = set(disabled)
        unknown = disabled - set(names) - {PATTERNS}
        if unknown:
            raise KeyError(f"unknown antipattern(s) {', '.join(sorted(unknown))}; known: "
                           f"{', '.join(names)}, {PATTERNS}")
        fixed = sorted(r.name for r in rules if r.name in disabled and not r.switchable)
        if fixed:
            raise ValueError(f"antipattern(s) {', '.join(fixed)} cannot be switched off")

        def on(r) -> bool:
            if not r.switchable:
                return True
            return enabled and r.name not in disabled and (ours or r.origin != OURS)

        self.grammar = grammar
        self.active = [r for r in rules if on(r)]
        self.rules = [tuple((r.name, r.test) for r in self.active if r.applies_to(e, grammar))
                      for e in grammar.entries]
        self.counts = {r.name: 0 for r in rules}
        self.by_size: dict[str, list[int]] = {}
        # the game's patterns
        self.patterns: dict[str, list] = {}
        self.unmatchable: list[str] = []
        self.max_pattern = 0
        use_patterns = enabled and PATTERNS not in disabled
        for node in grammar.patterns:
            text = to_text(node)
            tree = _tree(node, grammar)
            if tree is None:
                self.unmatchable.append(text)
                continue
            self.counts["pattern " + text] = 0
            if use_patterns:
                self.patterns.setdefault(tree[0], []).append(("pattern " + text, tree))
                self.max_pattern = max(self.max_pattern, _size(tree))
        self.pattern_names = [n for n in self.counts if n.startswith("pattern ")]

    def names(self) -> list[str]:
        """The rules in force, in order (patterns first)."""
        pats = [name for lst in self.patterns.values() for name, _ in lst]
        return pats + [r.name for r in self.active]

    def _credit(self, name: str, length: int):
        self.counts[name] += 1
        row = self.by_size.get(name)
        if row is None:
            row = self.by_size[name] = []
        while len(row) <= length:
            row.append(0)
        row[length] += 1

    def reject(self, st, entry: int, ch: tuple, free: bool, length: int) -> str | None:
        """The name of the first rule that removes the node (counted), or None."""
        if length <= self.max_pattern:
            pats = self.patterns.get(st.ekeys[entry])
            if pats:
                for name, tree in pats:
                    if st.equal_tree(ch, tree):
                        self._credit(name, length)
                        return name
        for name, test in self.rules[entry]:
            if test(st, ch, free):
                self._credit(name, length)
                return name
        return None

    @property
    def pruned(self) -> int:
        return sum(self.counts.values())


__all__ = ["Matcher", "PATTERNS"]
