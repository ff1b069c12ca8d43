"""Sketching without an LLM: a top-down search over sketches, a bottom-up
search inside each hole, under one time budget (docs/agent.md section 5).

    1. the opening: the game's `reference` policy (if it has one) and its
       `original` (the baseline, scored first as in a plain search), then a
       plain bottom-up search for a share of the budget (`plain_fraction`,
       or `plain_candidates` candidates);
    2. the sketches: the best programs found so far (the `parents`: the
       baseline and every discovery, by min score, then size, then order
       found) get typed holes punched into them, one sketch per subterm
       (the subterm replaced by `HOLE:its type`), and, for the best program
       P and each other parent Q, `(if HOLE:bool P Q)` and `(if HOLE:bool Q P)`;
    3. each sketch is searched bottom-up (`synth.sketch.SketchSource`'s
       fragment stream) up to a fragment bound, bounds rising through
       `hole_sizes`: all sketches of the best parent at the smallest bound,
       then the next parent's, ..., then the next bound. A new best changes
       the ranking at once, so the next sketch is punched into it
       (hill-climbing over structures; every sketch tried once per bound).
       When no sketch is left, the plain search goes on.

Everything is one `synth.search.Search` over one stream of candidates: one
worker pool, one clock, one policy-test count, early stop against the best
so far, discoveries and the best settled in stream order, a search's records
and output (history.jsonl, summary.json, best.dsl). A completed program
already scored (from another sketch or the plain phase) is not scored again.
The stream is pulled in the search's own thread (no prefetch), so a sketch
is chosen from what has been settled when its turn comes: with `workers=0`
and no time-based limit reached (`plain_candidates`, `sketch_candidates`,
`max_sketches`), a run is deterministic.
"""
from __future__ import annotations

import bisect
import time
from dataclasses import dataclass, field, fields, replace
from typing import Any

from dsl.errors import DslError
from dsl.grammar import HOLE
from dsl.syntax import Node, parse, to_text
from dsl.typecheck import analyse
from dsl.types import Type
from synth.protocol import GameFactory, SpecLike
from synth.search import Best, Enumeration, Search, SearchConfig, SearchResult
from synth.sketch import SketchError, SketchSource, _env

DEFAULT_HOLE_SIZES = (4, 6, 8)
# no fragment may hold a constant condition: a hole punched where a condition was, filled with true
# or false, leaves a dead branch in the program (the plain search's if-condition rule, for holes)
CONSTANT_CONDITIONS = ("true", "false")


@dataclass
class AutoConfig:
    plain_fraction: float = 0.25             # share of the time budget for the opening plain search
    plain_candidates: int | None = None      # or: this many plain candidates (deterministic)
    hole_sizes: tuple[int, ...] = DEFAULT_HOLE_SIZES   # fragment bounds, in turn
    sketch_candidates: int | None = None     # most completions scored per sketch (None: sketch_seconds)
    sketch_seconds: float | None = None      # per-sketch time slice (None: 5% of the budget, >= 5 s)
    max_sketches: int | None = None          # stop after this many sketches
    parents: int = 4                         # how many of the best programs get holes
    reference: bool = True                   # score the game's reference policy first

    def check(self):
        if not 0.0 <= self.plain_fraction < 1.0:
            raise ValueError(f"--plain-fraction must be in [0, 1), got {self.plain_fraction:g}")
        if self.plain_candidates is not None and self.plain_candidates < 0:
            raise ValueError(f"--plain-candidates must be at least 0, got {self.plain_candidates}")
        if not self.hole_sizes or any(h < 1 for h in self.hole_sizes):
            raise ValueError(f"--hole-sizes must be positive sizes, got {list(self.hole_sizes)}")
        if self.sketch_candidates is not None and self.sketch_candidates < 1:
            raise ValueError(f"--sketch-candidates must be at least 1, got {self.sketch_candidates}")
        if self.sketch_seconds is not None and not self.sketch_seconds > 0:
            raise ValueError(f"--sketch-seconds must be positive, got {self.sketch_seconds:g}")
        if self.max_sketches is not None and self.max_sketches < 0:
            raise ValueError(f"--max-sketches must be at least 0, got {self.max_sketches}")
        if self.parents < 1:
            raise ValueError(f"--parents must be at least 1, got {self.parents}")


@dataclass
class AutoSketchResult(SearchResult):
    """A search's result (the same fields, so that a search's and an auto
    sketch's summary.json read alike) plus the sketches tried."""
    tested: int = 0                                   # policy tests, every phase
    plain_tested: int = 0                             # candidates of the opening (reference included)
    sketches: list = field(default_factory=list)      # one dict per sketch searched, in order


def punch(node: Node, target: Node, hole: Node) -> Node:
    """`node` with the subterm `target` (by identity) replaced by `hole`."""
    if node is target:
        return hole
    if not node.args:
        return node
    args = tuple(punch(a, target, hole) for a in node.args)
    if all(a is b for a, b in zip(args, node.args)):
        return node
    return Node(node.op, args, hole=node.hole, value=node.value)


def subterm_types(program: Node, env) -> dict[int, Type]:
    """id(subterm) -> its type, for every subterm of a well-typed program."""
    _, res = analyse(program, env, Type.ACTION, origin="policy")
    out = {}
    for key, v in res.kinds.items():
        if key != "_keep":
            out[key[0]] = v[2]
    return out


def sketches_of(program: Node, env, types: frozenset, others=()) -> list[str]:
    """The sketches punched into `program`: one per subterm below the root
    whose type the search grammar builds (nearest the root first, then in
    reading order), then `(if HOLE:bool P Q)` and `(if HOLE:bool Q P)` for each Q
    in `others`. Sketch text, duplicates dropped."""
    try:
        typed = subterm_types(program, env)
    except DslError:
        return []
    depth: dict[int, int] = {id(program): 0}
    order = []
    for k, n in enumerate(program.walk()):
        d = depth[id(n)]
        for a in n.args:
            depth[id(a)] = d + 1
        if n is not program:
            order.append((d, k, n))
    out: list[str] = []
    seen = set()
    for _, _, n in sorted(order, key=lambda x: (x[0], x[1])):
        t = typed.get(id(n))
        if t is None or t not in types:
            continue
        text = to_text(punch(program, n, Node(HOLE, hole=t)))
        if text not in seen:
            seen.add(text)
            out.append(text)
    if Type.BOOL in types:
        p = to_text(program)
        for q in others:
            for a, b in ((p, q), (q, p)):
                text = f"(if {HOLE}:bool {a} {b})"
                if text not in seen:
                    seen.add(text)
                    out.append(text)
    return out


class AutoSketchSource:
    """The auto sketch's candidates as a search's source (see the module
    doc): the reference, the plain enumeration, then each sketch's
    completions. It reads the search's settled results (`run.baseline`,
    `run.discoveries`) to choose the next sketch."""
    bounded = False                    # sketch completions may be longer than the plain bound

    def __init__(self, spec: SpecLike, config: SearchConfig, auto: AutoConfig):
        self.plain = Enumeration(spec, config)
        self.grammar, self.matcher = self.plain.grammar, self.plain.matcher
        self.store, self.filter = self.plain.store, self.plain.filter
        self.spec = spec
        self.cfg = config
        self.auto = auto
        self.sk_env = _env(spec)
        self.types = frozenset(self.grammar.types)
        self.tried: set[tuple[str, int]] = set()
        self.sketches: list[dict] = []
        self._starts: list[int] = []           # first stream index of each segment
        self._labels: list[str] = []           # what made it: reference, search, sketch N
        self._cache: dict[tuple, list[str]] = {}
        self._capped = False
        self.plain_tested = 0

    # --- what was found -------------------------------------------------------------
    def parents(self, run: Search) -> list[Best]:
        """The best programs so far: the baseline and the discoveries, by min
        score (higher first), then size, then order found; distinct programs."""
        pool = ([run.baseline] if run.baseline is not None else []) + list(run.discoveries)
        pool.sort(key=lambda b: (-b.score, b.size, b.index))
        out, seen = [], set()
        for b in pool:
            if b.program not in seen and b.score > float("-inf"):
                seen.add(b.program)
                out.append(b)
        return out[: self.auto.parents]

    def origin(self, index: int) -> str:
        """Which phase made the candidate at `index`: reference, search (the
        plain enumeration) or sketch N (baseline for the baseline's index)."""
        if index < 0:
            return "baseline"
        k = bisect.bisect_right(self._starts, index) - 1
        return "search" if k < 0 else self._labels[k]

    def _segment(self, index: int, label: str):
        if self._starts and self._starts[-1] == index:
            self._labels[-1] = label
        else:
            self._starts.append(index)
            self._labels.append(label)

    def _next_sketch(self, run: Search) -> tuple[str, int, Best] | None:
        parents = self.parents(run)
        for bound in self.auto.hole_sizes:
            for rank, p in enumerate(parents):
                others = tuple(q.program for q in parents if q is not p) if rank == 0 else ()
                key = (p.program, others)
                texts = self._cache.get(key)
                if texts is None:
                    try:
                        node = parse(p.program, origin="policy")
                    except DslError:
                        node = None
                    texts = [] if node is None else sketches_of(node, self.sk_env, self.types, others)
                    self._cache[key] = texts
                for text in texts:
                    if (text, bound) not in self.tried:
                        self.tried.add((text, bound))
                        return text, bound, p
        return None

    def identity(self) -> dict:
        return {}

    def fields(self, event: str, run: Search) -> dict:
        if event == "best" and run.best is not None:
            return {"via": self.origin(run.best.index)}
        return {}

    # --- the stream -----------------------------------------------------------------
    def candidates(self, run: Search):
        """(index, program, size): the reference, the plain search's candidates,
        then each sketch's completions (see the module doc)."""
        auto, cfg = self.auto, self.cfg
        seen: set[str] = set()
        index = 0
        policies = self.spec.policies or {}
        ref = policies.get("reference") if auto.reference else None
        if ref:
            text: str | None = None
            try:
                node = parse(ref, origin=f"{self.spec.name}: policies.reference")
                text, size = to_text(node), node.size
            except DslError:
                text = None
            orig = policies.get("original") if cfg.baseline else None
            try:
                if text is not None and orig and to_text(parse(orig)) == text:
                    text = None             # the baseline already scores it
            except DslError:                # a bad original: the baseline says so; the reference stands
                pass
            if text is not None:
                seen.add(text)
                self._segment(index, "reference")
                yield index, text, size
                index += 1
        plain = self.plain.stream(0, run.c)       # (an auto sketch is never resumed)
        clock = time.perf_counter
        deadline = None
        if auto.plain_candidates is None and cfg.minutes is not None:
            deadline = run.t0 + 60.0 * cfg.minutes * auto.plain_fraction
        count = 0
        self._segment(index, "search")
        for _, text, size in plain:
            if auto.plain_candidates is not None and count >= auto.plain_candidates:
                break
            if deadline is not None and clock() >= deadline:
                break
            if text in seen:
                continue
            seen.add(text)
            count += 1
            yield index, text, size
            index += 1
        self.plain_tested = index
        run._emit("phase", phase="sketch", plain_candidates=index)
        slice_s = auto.sketch_seconds
        if slice_s is None and auto.sketch_candidates is None and cfg.minutes is not None:
            slice_s = max(5.0, 0.05 * 60.0 * cfg.minutes)
        plain_done = False
        while auto.max_sketches is None or len(self.sketches) < auto.max_sketches:
            nxt = self._next_sketch(run)
            if nxt is None:
                if plain_done:
                    return
                item = next(plain, None)      # nothing to sketch: the plain search goes on
                if item is None:
                    plain_done = True
                    continue
                if item[1] not in seen:
                    seen.add(item[1])
                    self._segment(index, "search")
                    yield index, item[1], item[2]
                    index += 1
                continue
            text, bound, parent = nxt
            sub_cfg = replace(cfg, minutes=None, max_size=bound, workers=0, max_candidates=None,
                              backend="serial")
            try:
                sub = SketchSource(self.spec, text, sub_cfg, CONSTANT_CONDITIONS)
            except (SketchError, DslError, ValueError):
                continue
            rec: dict[str, Any] = {"n": len(self.sketches) + 1, "sketch": to_text(sub.sk.node),
                                   "hole": str(sub.sk.type), "bound": bound, "parent": parent.program,
                                   "parent_score": parent.score}
            run._emit("sketch", **rec)
            rec.update(first=index, candidates=0)
            self.sketches.append(rec)
            self._segment(index, f"sketch {rec['n']}")
            fixed = sub.sk.node.size - sub.sk.holes
            end = None if slice_s is None else clock() + slice_s
            for _, program, fsize in sub.stream(0, run.c):
                if auto.sketch_candidates is not None and rec["candidates"] >= auto.sketch_candidates:
                    break
                if end is not None and clock() >= end:
                    break
                if program in seen:
                    continue
                seen.add(program)
                rec["candidates"] += 1
                yield index, program, fixed + sub.sk.holes * fsize
                index += 1
        self._capped = True

    # --- the result -----------------------------------------------------------------
    def result(self, run: Search, res: SearchResult) -> AutoSketchResult:
        if self._capped and res.stopped == "exhausted":
            res.stopped = "sketches"
        base = {f.name: getattr(res, f.name) for f in fields(SearchResult)}
        return AutoSketchResult(**base, tested=res.counters["tested"], plain_tested=self.plain_tested,
                                sketches=[dict(s) for s in self.sketches])


def auto_sketch_search(spec: SpecLike, config: SearchConfig, auto: AutoConfig | None = None, on_record=None,
                       game_factory: GameFactory | None = None) -> Search:
    """The auto sketch search (see the module doc): a `Search` over an
    `AutoSketchSource`; its `run()` gives an `AutoSketchResult`. `config` is
    the search's (budget, workers, seeds, the plain phase's size bound,
    antipatterns); `auto` the sketching's."""
    auto = auto or AutoConfig()
    auto.check()
    config = replace(config, prefetch=False)      # a sketch is chosen from what has settled
    if config.minutes is None and auto.max_sketches is None:
        raise ValueError("an auto sketch needs an end: --minutes or --max-sketches")
    return Search(spec, config, on_record, game_factory, source=AutoSketchSource(spec, config, auto))


def autosketch(spec: SpecLike, config: SearchConfig, auto: AutoConfig | None = None, on_record=None,
               game_factory: GameFactory | None = None) -> AutoSketchResult:
    """Run one auto sketch search (see the module doc)."""
    return auto_sketch_search(spec, config, auto, on_record, game_factory).run()


__all__ = ["AutoConfig", "AutoSketchResult", "AutoSketchSource", "DEFAULT_HOLE_SIZES", "auto_sketch_search",
           "autosketch", "punch", "sketches_of", "subterm_types"]
