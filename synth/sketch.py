"""Sketch search: the original's `(search (subtype T) (shape ...SUB...) (length N)
(antiPatterns ...))` (the search command of mxgmn/BeyondTheGrid), as a search
over a stream of completed programs.

* A sketch is a policy with holes: `HOLE:type`, or `HOLE` / `SUB` whose type is
  read from its position (the one type with which the sketch checks as an
  action). Every occurrence gets the same fragment, so all holes share one type.
* The fragments are the hole type's expressions, enumerated by the search's
  own `Store` (grammar order, by size, the antipatterns and the game's
  patterns, plus the sketch's own patterns, which restrict the fragment only).
  A fragment with a free `#0` is allowed only when every hole is under a
  binder that binds the enumerator's `#0` (inside maxDirection's argument).
* `max_size` bounds the fragment's node count only (default 10, the
  original's). The whole-policy filters (`synth.filter`, the original's
  GoodCandidate) are applied to the completed program, except the game's
  `min_length` (the bound is on the fragment).
* Scoring is the search's (`synth.search.Search`, whose loop this reuses):
  min over seeds, hardest seed first, early stop against the best of fragment
  size <= the candidate's; no baseline (the original's sketch mode), no
  held-out seeds. A candidate's `size` is its fragment's size, so `by_length`
  is the original's "Best policies of each SUB length": for each bound l, the
  best completed policy over fragments of size <= l (cumulative).

```python
from synth.sketch import sketch
res = sketch(spec, "(if (< constant (distance self cheese)) HOLE (goto cheese))",
             SearchConfig(max_size=6, seeds=3, workers=0), antipatterns=["(goto button)"],
             game_factory=game_from_source)
res.by_size   # [{"size": l, "fragment", "fragment_size", "policy", "policy_size", "score", "scores"}]
```
"""
from __future__ import annotations

import re
from collections import Counter
from dataclasses import asdict, dataclass, replace

from dsl.errors import DslError
from dsl.grammar import HOLE
from dsl.syntax import Node, parse, to_text
from dsl.typecheck import analyse, check
from dsl.types import Type
from synth.grammar import SearchGrammar, search_grammar
from synth.matcher import _tree
from synth.protocol import GameFactory, SpecLike
from synth.search import Best, Enumeration, Search, SearchConfig, SearchResult, _finite, bounded_grammar

SUB = "SUB"
ILL_TYPED = "ill-typed"         # a completion the DSL refuses (counted with the filters)
DEFAULT_MAX_SIZE = 10           # the original's default `length`
_BARE_HOLE = re.compile(r"(?<![^\s()])HOLE(?![^\s()])")


class SketchError(ValueError):
    """A sketch that cannot be searched (one line)."""


@dataclass(frozen=True)
class Sketch:
    text: str
    node: Node                 # every hole a Node(HOLE, hole=type)
    type: Type                 # the holes' type
    holes: int                 # occurrences
    binder: bool               # every occurrence is under a binder of #0: fragments may use #0


def _env(spec: SpecLike):
    me = spec.player_template
    env_of = getattr(me, "env", None)
    if callable(env_of):
        env = env_of(effects=False)
    else:                                      # a bare SpecLike: the sensors are all a policy reads
        from dsl.env import Env
        env = Env(names={s.name: (i, s.type) for i, s in enumerate(me.sensors)},
                  templates=tuple(spec.template_names), effects=False)
    return env.replace(holes=True, effects=False)


def _map_holes(node: Node, fn) -> Node:
    """`node` with each hole (a typed HOLE, or the untyped leaf SUB) replaced by fn(hole)."""
    if node.op == HOLE or (node.op == SUB and not node.args and node.value is None):
        return fn(node)
    if not node.args:
        return node
    args = tuple(_map_holes(a, fn) for a in node.args)
    if all(a is b for a, b in zip(args, node.args)):
        return node
    return Node(node.op, args, hole=node.hole, pos=node.pos, value=node.value, sugar=node.sugar)


def fill(node: Node, fragment: Node) -> Node:
    """The sketch with every hole replaced by `fragment`."""
    return _map_holes(node, lambda h: fragment)


def fragment_of(sketch: Node, program: Node) -> Node | None:
    """The fragment that fills `sketch`'s first hole in `program` (None: no match)."""
    if sketch.op == HOLE:
        return program
    if sketch.op != program.op or len(sketch.args) != len(program.args):
        return None
    for a, b in zip(sketch.args, program.args):
        got = fragment_of(a, b)
        if got is not None:
            return got
    return None


def parse_sketch(text: str, spec: SpecLike, grammar: SearchGrammar | None = None) -> Sketch:
    """Parse and type a sketch for the game; SketchError or DslError (one line)."""
    g = grammar or search_grammar(spec)
    env = _env(spec)
    node = parse(_BARE_HOLE.sub(SUB + " ", text), origin="sketch")
    found: list[Node] = []

    def collect(h: Node) -> Node:
        found.append(h)
        return h
    _map_holes(node, collect)
    if not found:
        raise SketchError(f"a sketch needs a hole ({HOLE}, {HOLE}:type or {SUB}): {to_text(node)}")
    typed = {h.hole for h in found if h.op == HOLE}
    if len(typed) > 1:
        raise SketchError("every hole gets the same fragment, so all must have one type; got "
                          + ", ".join(sorted(str(t) for t in typed)))
    tries = list(typed) if typed else list(g.types)
    fits, errors = [], []
    for t in tries:
        filled = _map_holes(node, lambda h, t=t: Node(HOLE, hole=t, pos=h.pos))
        # for the checker only: a hole may mention #0 (the fragment may), so
        # maxDirection's "body depends on #0" test must not fail on one; the
        # checker types a hole without looking below it
        probe = _map_holes(node, lambda h, t=t: Node(HOLE, (Node("#0"),), hole=t, pos=h.pos))
        try:
            _, res = analyse(probe, env, Type.ACTION, source=text, origin="sketch")
        except DslError:
            try:                    # the message, without the probe's #0
                analyse(filled, env, Type.ACTION, source=text, origin="sketch")
                errors.append(f"the sketch does not type with a {t} hole")
            except DslError as exc:
                errors.append(exc.one_line())
            continue
        fits.append((t, filled, res))
    if not fits:
        msg = Counter(errors).most_common(1)[0][0] if errors else "no hole type fits"
        if not typed:
            msg += f" (no hole type fits here; write {HOLE}:type)"
        raise SketchError(msg)
    if len(fits) > 1:
        raise SketchError(f"the hole's type is ambiguous here ({', '.join(str(f[0]) for f in fits)}); "
                          f"write {HOLE}:type")
    t, filled, res = fits[0]
    if t not in g.types:
        raise SketchError(f"{spec.name}'s search grammar builds no {t} expression for the hole")
    var = next((e.ret for e in g.entries if e.name == "#0"), None)
    binders = [key[1] for key, v in res.kinds.items() if key != "_keep" and v[0] == "hole"]
    under = bool(binders) and all(len(b) > 0 and b[0] is var for b in binders)
    return Sketch(text, filled, t, len(found), under)


def parse_antipatterns(texts, grammar: SearchGrammar) -> tuple[Node, ...]:
    """The sketch's own patterns (DSL text; may use #0); SketchError if one can
    match nothing in the grammar."""
    out = []
    for text in texts:
        node = parse(text, origin="antipattern")
        if _tree(node, grammar) is None:
            raise SketchError(f"antipattern {to_text(node)} can match nothing: it uses something "
                              f"outside {grammar.game}'s search grammar or a wrong argument count")
        out.append(node)
    return tuple(out)


class _View:
    """One action as CandidateFilter reads it (length, free, mask of node 0)."""
    __slots__ = ("length", "free", "mask")

    def __init__(self):
        self.length, self.free, self.mask = [0], [False], [0]


@dataclass
class SketchResult:
    game: str
    sketch: str
    hole: str                          # the holes' type
    binder: bool                       # fragments may use #0
    max_size: int
    antipatterns: list
    by_size: list                      # per bound l: the best completed policy over fragments <= l
    tested: int
    search: SearchResult
    best: Best | None = None           # the best overall (for Recorder: best.dsl, best.png)
    elapsed: float = 0.0
    stopped: str = ""

    def to_json(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k not in ("search", "best")}
        d["best"] = None if self.best is None else asdict(self.best)
        d["search"] = self.search.to_json()
        return _finite(d)


class SketchSource(Enumeration):
    """A sketch's completions as a search's candidate source (see the module
    doc): the hole type's fragments, each filled into the sketch, the
    whole-policy filters applied to the completed program. `config` is the
    search's (its max_size bounds the fragment)."""

    def __init__(self, spec: SpecLike, sketch_text: str, config: SearchConfig, antipatterns=()):
        config = self.configure(config)         # the fragment bound first: the grammar is built from it
        base = search_grammar(spec)
        sk = parse_sketch(sketch_text, spec, base)
        local = parse_antipatterns(antipatterns, base)
        # the rules see the game's grammar (an *action* with a free #0 is no
        # program); the store builds the hole's type
        rules_g = replace(bounded_grammar(spec, config), min_length=1, patterns=tuple(base.patterns) + local)
        super().__init__(spec, config, grammar=replace(rules_g, goal=sk.type), rules=rules_g)
        self.sk = sk
        self.local = [to_text(n) for n in local]
        self.env = _env(spec).replace(holes=False)
        # the entries the fixed part of the sketch contains, as the store's mask bits
        mask = 0
        for n in sk.node.walk():
            k = self.grammar.key_of(n.op) if n.op != HOLE else None
            if k is not None:
                mask |= 1 << self.grammar.index[k]
        self.fixed_mask = mask
        self._view = _View()

    @staticmethod
    def configure(config: SearchConfig) -> SearchConfig:
        """The search's config for a sketch: no baseline (the original's sketch
        mode), no held-out seeds, the fragment bound defaulting to the original's."""
        return replace(config, baseline=False, heldout=False, max_size=config.max_size or DEFAULT_MAX_SIZE)

    def identity(self) -> dict:
        # what a resumed sketch search must share with the one it continues
        return {"sketch": to_text(self.sk.node), "sketch_antipatterns": sorted(self.local)}

    def fields(self, event: str, run: Search) -> dict:
        if event != "start":
            return {}
        return {"sketch": to_text(self.sk.node), "hole": str(self.sk.type), "binder": self.sk.binder,
                "sketch_antipatterns": self.local}

    def _accept(self, i: int) -> Node | None:
        """The completed program of the hole type's expression i, or None
        (the whole-policy filters on the completion; ill-typed completions
        counted with them)."""
        st, sk, view = self.store, self.sk, self._view
        view.length[0] = st.length[i]
        view.free[0] = st.free[i] and not sk.binder
        view.mask[0] = st.mask[i] | self.fixed_mask
        if self.filter.reject(view, 0) is not None:
            return None
        program = fill(sk.node, st.node(i))
        try:                   # e.g. a maxDirection whose body only the fragment could make depend on #0
            check(program, self.env, Type.ACTION, origin="policy")
        except DslError:
            self.filter.counts[ILL_TYPED] = self.filter.counts.get(ILL_TYPED, 0) + 1
            return None
        return program

    def _text(self, i: int, kept: Node) -> str:
        return to_text(kept)

    def result(self, run: Search, res: SearchResult) -> SketchResult:
        scores = {d.index: d.scores for d in res.discoveries}
        by_size = []
        for row in res.by_length:
            program = parse(row["program"])
            frag = fragment_of(self.sk.node, program)
            by_size.append({"size": row["length"], "fragment": None if frag is None else to_text(frag),
                            "fragment_size": row["size"], "policy": row["program"],
                            "policy_size": program.size, "score": row["score"],
                            "scores": scores.get(row["index"], {})})
        return SketchResult(run.spec.name, to_text(self.sk.node), str(self.sk.type), self.sk.binder,
                            int(self.grammar.max_length or 0), self.local, by_size, res.counters["tested"],
                            res, res.best, res.elapsed, res.stopped)


def sketch_search(spec: SpecLike, sketch_text: str, config: SearchConfig, antipatterns=(), on_record=None,
                  game_factory: GameFactory | None = None, checkpoint=None, resume: dict | None = None) -> Search:
    """A `Search` over a sketch's completions (`SketchSource`); its `run()`
    gives a `SketchResult`."""
    source = SketchSource(spec, sketch_text, config, antipatterns)
    return Search(spec, SketchSource.configure(config), on_record, game_factory, checkpoint, resume, source=source)


def sketch(spec: SpecLike, sketch_text: str, config: SearchConfig, antipatterns=(), on_record=None,
           game_factory: GameFactory | None = None) -> SketchResult:
    """Run one sketch search (see the module doc)."""
    return sketch_search(spec, sketch_text, config, antipatterns, on_record, game_factory).run()


__all__ = ["DEFAULT_MAX_SIZE", "SUB", "Sketch", "SketchError", "SketchResult", "SketchSource", "fill",
           "fragment_of", "parse_antipatterns", "parse_sketch", "sketch", "sketch_search"]
