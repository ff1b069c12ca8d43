"""The whole-policy filters: the original's `GoodCandidate` (Search.cs).

An action the enumerator kept is a candidate only if

* its length is at least the game's `min_length` (too-short);
* it has no free #0 (free-var; the scoping rule already keeps such actions
  out of the bags, so this never fires in a search, as in the original);
* it contains `go` or `goto` (no-movement);
* it contains `use` where the player has an onUse (no-use);
* it reads every sensor flagged `required` (missing <sensor>).

Checked in that order; a rejected action is credited to the first reason.
"""
from __future__ import annotations

TOO_SHORT, FREE_VAR, NO_MOVEMENT, NO_USE = "too-short", "free-var", "no-movement", "no-use"


def missing(sensor: str) -> str:
    return f"missing {sensor}"


class CandidateFilter:
    def __init__(self, grammar):
        self.min_length = grammar.min_length
        bit = {e.key: 1 << i for i, e in enumerate(grammar.entries)}
        self.move = bit.get("go", 0) | bit.get("goto", 0)
        self.use = bit.get("use", 0) if grammar.has_use else 0
        self.need_use = grammar.has_use
        self.required = []
        for name in grammar.required:
            b = bit.get("$" + name)
            if b is None:
                raise ValueError(f"required sensor '{name}' is not in the search grammar")
            self.required.append((missing(name), b))
        self.reasons = [TOO_SHORT, FREE_VAR, NO_MOVEMENT, NO_USE] + [r for r, _ in self.required]
        self.counts = {r: 0 for r in self.reasons}

    def reason(self, st, i: int) -> str | None:
        """Why action i is no candidate (uncounted), or None."""
        if st.length[i] < self.min_length:
            return TOO_SHORT
        if st.free[i]:
            return FREE_VAR
        m = st.mask[i]
        if not m & self.move:
            return NO_MOVEMENT
        if self.need_use and not m & self.use:
            return NO_USE
        for r, b in self.required:
            if not m & b:
                return r
        return None

    def reject(self, st, i: int) -> str | None:
        """As `reason`, counted."""
        r = self.reason(st, i)
        if r is not None:
            self.counts[r] += 1
        return r

    @property
    def rejected(self) -> int:
        return sum(self.counts.values())


__all__ = ["CandidateFilter", "FREE_VAR", "NO_MOVEMENT", "NO_USE", "TOO_SHORT", "missing"]
