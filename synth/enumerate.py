"""Bottom-up enumeration by size, exactly as the original's `Store` (Store.cs).

* Length 1: the grammar's argument-less entries, in grammar order.
* Length L = 2, 3, ...: for each operator in grammar order, for each
  composition of L-1 into its arity's parts in the original's
  `Helper.Partitions` order (lexicographic: [1,3], [2,2], [3,1]), an
  odometer over the children's bags `bags[type][length]` with the last child
  varying fastest.
* A node enters its bag only if the matcher accepts it, and then gets the
  next global id; ids in creation order are the canonical order the
  antipatterns' `ch0 < ch1` rules use. The store never builds a tree twice,
  so two ids are equal exactly when their trees are.
* `free` is the original's `dbtype`: whether the node mentions #0 outside a
  binder. `#0` is free; a binder (maxDirection) is not; any other node is
  free when a child is.
* Candidates are the goal-type (action) nodes, by length, in creation order.

Size is the node count. Generation is lazy: `actions()` builds one length at
a time and yields each action the moment it is made, so a search can start
scoring before a length is complete. With a length bound, a node is only
built if an action within the bound could contain it (the grammar's
`overheads`): that leaves out nodes no candidate can use and changes neither
the candidates nor their order (ids keep their relative order).
"""
from __future__ import annotations

from collections.abc import Iterator
from itertools import product

from dsl.syntax import Node, to_text


class Halted(Exception):
    """Raised inside a level when `Store.stop` is set (a search ending while
    its enumeration thread runs)."""


def partitions(total: int, k: int) -> list[tuple[int, ...]]:
    """The compositions of `total` into k positive parts, in the original's
    `Helper.Partitions` order (divider positions ascending, which is
    lexicographic order of the parts); [] when total < k."""
    if k <= 0:
        raise ValueError(f"wrong k = {k}")
    if total < k:
        return []
    if k == 1:
        return [(total,)]
    out = []
    for first in range(1, total - k + 2):
        for rest in partitions(total - first, k - 1):
            out.append((first,) + rest)
    return out


class Store:
    """The shared node array and the bags (the original's `Expression.nodes`
    and `Store.bags`). Node i: `ent[i]` (grammar entry), `key[i]`, `ch[i]`
    (children ids), `length[i]`, `free[i]`, `mask[i]` (bit set of the
    entries it contains)."""

    def __init__(self, grammar, matcher=None, max_length: int | None = None, bound: bool = True):
        self.g = grammar
        self.matcher = matcher
        self.max_length = max_length
        self.entries = grammar.entries
        self.ekeys = [e.key for e in grammar.entries]
        self.bit = {e.key: 1 << i for i, e in enumerate(grammar.entries)}
        self.ent: list[int] = []
        self.key: list[str] = []
        self.ch: list[tuple] = []
        self.length: list[int] = []
        self.free: list[bool] = []
        self.mask: list[int] = []
        self.bags: dict = {t: [[]] for t in grammar.types}
        self.size = 0                  # lengths complete
        self.current = 0               # the length being built
        self.considered = 0            # nodes formed (kept or not)
        self.built = [0]               # kept per length, all types
        self.goal_built = [0]          # kept per length, goal type
        self._skip: dict[int, frozenset] = {}
        if bound and max_length is not None:
            over = grammar.overheads()
            for n in range(1, max_length + 1):
                self._skip[n] = frozenset(t for t in grammar.types
                                          if t not in over or n + over[t] > max_length)
        self._nodes: dict[int, Node] = {}
        self.stop = False              # set from another thread to end a level early (Halted)

    # --- queries the antipatterns use ---------------------------------------------
    def has(self, i: int, key: str) -> bool:
        """Whether node i contains an entry `key` (itself included)."""
        return bool(self.mask[i] & self.bit.get(key, 0))

    def contains(self, a: int, b: int) -> bool:
        """Whether tree b is a subtree of tree a (a itself included)."""
        if a == b:
            return True
        if self.length[a] <= self.length[b] or self.mask[b] & ~self.mask[a]:
            return False
        for c in self.ch[a]:  # noqa: SIM110 (the matcher's hot path: no generator per node)
            if self.contains(c, b):
                return True
        return False

    def contains_factor(self, a: int, cond: int) -> bool:
        """The original's ContainsAnyAndFactor: a contains cond or, for an
        `and` condition, any of its conjuncts."""
        if self.key[cond] == "and":
            return any(self.contains_factor(a, c) for c in self.ch[cond])
        return self.contains(a, cond)

    def equal_tree(self, ch: tuple, tree) -> bool:
        """Whether children `ch` equal the children of pattern `tree`."""
        kids = tree[1]
        if len(kids) != len(ch):
            return False
        for c, t in zip(ch, kids):  # noqa: SIM110 (as contains)
            if self.key[c] != t[0] or not self.equal_tree(self.ch[c], t):
                return False
        return True

    # --- building ---------------------------------------------------------------------
    def _add(self, entry: int, ch: tuple, length: int, free: bool, mask: int) -> int | None:
        if self.stop:
            raise Halted
        self.considered += 1
        m = self.matcher
        if m is not None and m.reject(self, entry, ch, free, length) is not None:
            return None
        i = len(self.key)
        self.ent.append(entry)
        self.key.append(self.ekeys[entry])
        self.ch.append(ch)
        self.length.append(length)
        self.free.append(free)
        self.mask.append(mask)
        self.bags[self.entries[entry].ret][length].append(i)
        return i

    def level(self, n: int) -> Iterator[int]:
        """Build length n (n = size + 1); yield each goal-type node as it is made."""
        if n != self.size + 1:
            raise ValueError(f"length {n} built out of order (next is {self.size + 1})")
        g, bags = self.g, self.bags
        goal = g.goal
        for bag in bags.values():
            bag.append([])
        self.current = n
        skip = self._skip.get(n, frozenset())
        before, goal_before = len(self.key), len(bags[goal][n]) if goal in bags else 0
        if n == 1:
            for ei in g.constants:
                e = self.entries[ei]
                if e.ret in skip:
                    continue
                i = self._add(ei, (), 1, e.name == "#0", 1 << ei)
                if i is not None and e.ret is goal:
                    yield i
        else:
            free_l, mask_l = self.free, self.mask
            for ei in g.operators:
                e = self.entries[ei]
                if e.ret in skip:
                    continue
                binds = e.binds
                ebit = 1 << ei
                yields = e.ret is goal
                for parts in partitions(n - 1, e.arity):
                    lists = [bags[t][p] for t, p in zip(e.args, parts)]
                    if not all(lists):
                        continue
                    for ch in product(*lists):
                        mask = ebit
                        free = False
                        for c in ch:
                            mask |= mask_l[c]
                            if free_l[c]:
                                free = True
                        if binds:
                            free = False
                        i = self._add(ei, ch, n, free, mask)
                        if i is not None and yields:
                            yield i
        self.built.append(len(self.key) - before)
        self.goal_built.append((len(bags[goal][n]) if goal in bags else 0) - goal_before)
        self.size = n

    def build(self, max_length: int) -> Store:
        """Every length up to `max_length`, completely."""
        for n in range(self.size + 1, max_length + 1):
            for _ in self.level(n):
                pass
        return self

    def actions(self, max_length: int | None = None) -> Iterator[int]:
        """Goal-type nodes by length (the original's flattened bags[TUPLE]),
        building lengths as they are needed; `max_length` None: no end."""
        end = max_length if max_length is not None else self.max_length
        while end is None or self.size < end:
            yield from self.level(self.size + 1)

    def count(self, t, length: int) -> int:
        bags = self.bags.get(t)
        return len(bags[length]) if bags is not None and length < len(bags) else 0

    # --- reading nodes back ------------------------------------------------------------------
    def node(self, i: int) -> Node:
        """Node i as a DSL tree (shared subtrees are shared)."""
        got = self._nodes.get(i)
        if got is None:
            got = Node(self.entries[self.ent[i]].name, tuple(self.node(c) for c in self.ch[i]))
            if self.length[i] <= 3:            # small trees are reused everywhere
                self._nodes[i] = got
        return got

    def text(self, i: int) -> str:
        return to_text(self.node(i))


__all__ = ["Halted", "Store", "partitions"]
