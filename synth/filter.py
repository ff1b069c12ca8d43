"""The static filter: candidates that cannot act as the game needs are
discarded before any simulation (paper section 5.1).

* No movement operator (`go`, `goto`): the character never steers.
* The game has an onUse trigger for the policy's character and the program
  never presses `use`: it cannot score what `use` unlocks.
"""
from __future__ import annotations

from dsl.grammar import MOVEMENT_RULES
from dsl.syntax import Node

NO_MOVEMENT = "no-movement"
NO_USE = "no-use"
REASONS = (NO_MOVEMENT, NO_USE)


class StaticFilter:
    """`reject(node)` gives the reason a candidate is discarded, or None; counts per reason."""

    def __init__(self, has_use: bool):
        self.has_use = has_use
        self.counts = {r: 0 for r in REASONS}

    def reject(self, node: Node) -> str | None:
        ops = {n.op for n in node.walk()}
        if not ops & MOVEMENT_RULES:
            reason = NO_MOVEMENT
        elif self.has_use and "use" not in ops:
            reason = NO_USE
        else:
            return None
        self.counts[reason] += 1
        return reason

    @property
    def rejected(self) -> int:
        return sum(self.counts.values())


__all__ = ["StaticFilter", "NO_MOVEMENT", "NO_USE", "REASONS"]
