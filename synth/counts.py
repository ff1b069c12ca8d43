"""How big the search space is: candidates per size with and without the
antipatterns, and what each rule removed (`beyond-grid search GAME --counts`).

"Without antipatterns" counts every well-typed tree in which #0 occurs only
inside maxDirection (the one scoping rule), by a counting recursion over the
same grammar, so it reaches sizes far beyond what can be built; the
candidates among them are the trees that also pass the whole-policy filters
(length, go/goto, use, required sensors), counted by tracking which of those
each tree contains. "With" builds the space as the search does.
"""
from __future__ import annotations

from synth.enumerate import Store, partitions
from synth.filter import CandidateFilter
from synth.grammar import search_grammar
from synth.matcher import Matcher


def _features(grammar):
    """Bit per feature the whole-policy filters look for, per entry key."""
    feats = {}
    if "go" in grammar.index:
        feats["go"] = 1
    if "goto" in grammar.index:
        feats["goto"] = 1
    bit = 2
    use_bit = 0
    if grammar.has_use and "use" in grammar.index:
        feats["use"] = use_bit = bit
        bit <<= 1
    req_bits = 0
    for name in grammar.required:
        feats["$" + name] = bit
        req_bits |= bit
        bit <<= 1
    want = 1 | use_bit | req_bits
    return feats, want


def count_space(grammar, max_length: int) -> dict:
    """Without antipatterns: {"all": [n per length], "actions": [...],
    "candidates": [...]} (index = length; index 0 unused)."""
    feats, want = _features(grammar)
    goal = grammar.goal
    # table[(type, free)][length] = {features: count}
    table: dict = {}

    def cell(t, f, n):
        row = table.setdefault((t, f), [])
        while len(row) <= n:
            row.append({})
        return row[n]

    def add(t, f, n, feat, c):
        if t is goal and f:
            return                       # the scoping rule
        d = cell(t, f, n)
        d[feat] = d.get(feat, 0) + c

    for e in grammar.entries:
        if not e.args:
            add(e.ret, e.name == "#0", 1, feats.get(e.key, 0), 1)
    for n in range(2, max_length + 1):
        for e in grammar.entries:
            if not e.args:
                continue
            own = feats.get(e.key, 0)
            for parts in partitions(n - 1, e.arity):
                # fold the children one by one: {(free, features): count}
                acc = {(False, own): 1}
                for t, p in zip(e.args, parts):
                    nxt: dict = {}
                    for f in (False, True):
                        row = table.get((t, f))
                        if row is None or p >= len(row):
                            continue
                        for feat, c in row[p].items():
                            for (af, afeat), ac in acc.items():
                                k = (af or f, afeat | feat)
                                nxt[k] = nxt.get(k, 0) + ac * c
                    acc = nxt
                    if not acc:
                        break
                for (f, feat), c in acc.items():
                    add(e.ret, False if e.binds else f, n, feat, c)
    out = {"all": [0] * (max_length + 1), "actions": [0] * (max_length + 1),
           "candidates": [0] * (max_length + 1)}
    for (t, f), row in table.items():
        for n, d in enumerate(row):
            if n == 0 or n > max_length:
                continue
            total = sum(d.values())
            out["all"][n] += total
            if t is goal and not f:
                out["actions"][n] += total
                if n >= grammar.min_length:
                    out["candidates"][n] += sum(c for feat, c in d.items() if feat & want == want)
    return out


def counts(spec_or_grammar, max_length: int, disabled=(), ours: bool = True, antipatterns: bool = True) -> dict:
    """Per length: every expression and the actions and candidates, without
    antipatterns (counted) and with them (built); and per rule the nodes it
    removed, in total and per length (a node removed by several rules is
    credited to the first)."""
    grammar = spec_or_grammar if hasattr(spec_or_grammar, "entries") else search_grammar(spec_or_grammar)
    raw = count_space(grammar, max_length)
    matcher = Matcher(grammar, disabled=disabled, ours=ours, enabled=antipatterns)
    st = Store(grammar, matcher, max_length=max_length, bound=False).build(max_length)
    filt = CandidateFilter(grammar)
    cand = [0] * (max_length + 1)
    goal_bags = st.bags.get(grammar.goal, [])
    for n in range(1, max_length + 1):
        if n < len(goal_bags):
            cand[n] = sum(1 for i in goal_bags[n] if filt.reject(st, i) is None)
    rows = []
    for n in range(1, max_length + 1):
        rows.append({"size": n, "all": raw["all"][n], "all_kept": st.built[n],
                     "actions": raw["actions"][n], "actions_kept": st.goal_built[n],
                     "candidates": raw["candidates"][n], "candidates_kept": cand[n]})
    return {"game": grammar.game, "grammar": grammar.describe(), "rows": rows,
            "pruned": matcher.pruned, "pruned_by": {k: v for k, v in matcher.counts.items() if v},
            "pruned_by_size": {k: v[1:] for k, v in matcher.by_size.items()},
            "filtered_by": dict(filt.counts), "rules": matcher.names(),
            "unmatchable_patterns": list(matcher.unmatchable)}


def ablation(spec_or_grammar, max_length: int, rules=None, ours: bool = True) -> dict:
    """Candidates per length with each rule switched off alone:
    {rule: [count per length 1..max]} (one enumeration per rule)."""
    from synth.antipatterns import ANTIPATTERNS
    from synth.matcher import PATTERNS
    grammar = spec_or_grammar if hasattr(spec_or_grammar, "entries") else search_grammar(spec_or_grammar)
    names = list(rules) if rules is not None else (
        [PATTERNS] + [r.name for r in ANTIPATTERNS if r.switchable and (ours or r.origin != "ours")])

    def candidates(disabled):
        m = Matcher(grammar, disabled=disabled, ours=ours)
        st = Store(grammar, m, max_length=max_length)
        filt = CandidateFilter(grammar)
        row = [0] * (max_length + 1)
        for i in st.actions():
            if filt.reason(st, i) is None:
                row[st.length[i]] += 1
        return row[1:]

    out = {"none": candidates(())}
    for name in names:
        out[name] = candidates((name,))
    return out


__all__ = ["ablation", "count_space", "counts", "sample_candidates"]


def sample_candidates(spec, n: int, pool: int = 3000) -> list:
    """n of the search's first `pool` candidates (actions, in enumeration
    order), evenly spread: the programs the engines' differential tests
    and benchmarks run (trees; dsl.to_text for their text)."""
    if n <= 0:
        return []
    g = search_grammar(spec)
    store = Store(g, Matcher(g), max_length=g.max_length)
    ids = []
    for i in store.actions():
        ids.append(i)
        if len(ids) >= pool:
            break
    step = max(1, len(ids) // n)
    return [store.node(i) for i in ids[::step][:n]]

