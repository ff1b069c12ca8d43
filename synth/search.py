"""The search loop: the original's `Search.BottomUp` (Search.cs), in parallel.

    grammar (synth.grammar) -> enumeration with antipatterns (synth.enumerate,
    synth.matcher) -> whole-policy filters (synth.filter) -> candidates in
    order -> rollouts (one candidate, one seed) on a worker pool -> records

* The baseline, the game file's own policy (`policies.original`), is scored
  first on every seed; it stands as the best of every length from its own.
* A candidate takes its seeds hardest first (`SeedStats`: running mean per
  seed, untested -1000, ties to the lower index), fixed when it starts.
* Early termination: after each seed, a candidate whose running minimum is at
  or below the best min-score among policies of length <= its own stops; the
  seeds it never ran count -inf. Those policies are the baseline (if no longer
  than it) and the candidates before it in enumeration order that have been
  scored: never a later one, so a stop is always one the serial original
  would make too.
* Candidates are settled in enumeration order: a candidate is a discovery
  when its full min-score beats every earlier candidate's (and the baseline,
  if it is no longer than the candidate), which is exactly when the serial
  original keeps it as a new best. So the discoveries, the best of each
  length and the best are those of the serial search, for any backend and
  worker count; only the seed orders, and so the rollout counts, depend on
  timing. With one worker (or none) everything is the serial original's.
* A "policy test" is a candidate scored; a discovery's `tests` is its place
  in enumeration order, counting from 1.

Everything a table or figure needs goes to `on_record` as dicts: start,
baseline, one per new overall best, periodic snapshots, errors, end.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import queue
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from dsl.syntax import parse
from dsl.syntax import size as node_size
from synth.enumerate import Halted, Store
from synth.evaluate import Candidate, Rollout, RolloutResult, SeedStats
from synth.filter import CandidateFilter
from synth.grammar import SearchGrammar, search_grammar
from synth.matcher import Matcher
from synth.pool import SerialPool, make_pool
from synth.protocol import GameFactory, SpecLike

BASELINE, HELDOUT = -1, -2          # Rollout.index of the baseline's and held-out rollouts
PREFETCH = 4096                     # candidates the enumeration thread may run ahead
STATE_VERSION = 1
CHECKPOINT_EVERY = 1.0              # seconds between checkpoints (and on every discovery)
# the options a resumed search must share with the one it continues (the
# others, e.g. minutes, workers, backend, may change)
RESUME_KEYS = ("max_size", "min_size", "seeds", "seed_order", "disabled", "ours", "antipatterns",
               "early_stop", "baseline", "max_candidates")


@dataclass
class SearchConfig:
    minutes: float | None = None        # time budget (None: until the candidates run out)
    max_size: int | None = None         # size bound (None: the game's search.max_length)
    min_size: int | None = None         # None: the game's search.min_length
    workers: int = 1
    backend: str = "local"              # local | ray | serial
    address: str | None = None          # Ray cluster address
    seeds: int | None = None            # use the first N evaluation seeds (None: all)
    seed_order: str = "learned"         # learned (the original's hardest first) | fixed
    disabled: tuple[str, ...] = ()      # antipatterns switched off by name ("patterns": the game's)
    ours: bool = True                   # False: none of the project's own antipatterns (the original's space)
    antipatterns: bool = True           # False: none at all but the scoping rule
    early_stop: bool = True             # False: every candidate runs every seed (for checking)
    baseline: bool = True               # score the game's own policy first, as the original
    heldout: bool = True                # score the best on held-out seeds at the end
    snapshot_every: float = 10.0        # seconds between snapshot records
    max_candidates: int | None = None   # stop after this many candidates (benchmarks, tests)
    prefetch: bool = True               # enumerate in a thread while rollouts run (not with serial)
    memo_mb: float = 2048.0             # behavioural memo per worker (MiB); 0: none (--no-memo)
    baseline_scores: dict | None = None  # the baseline's known score per seed (an earlier search's):
                                         # taken as given instead of rolled out again

    def check(self):
        if self.minutes is not None and not self.minutes > 0:
            raise ValueError(f"--minutes must be positive, got {self.minutes}")
        if self.max_size is not None and self.max_size < 1:
            raise ValueError(f"--max-size must be at least 1, got {self.max_size}")
        if self.min_size is not None and self.min_size < 1:
            raise ValueError(f"--min-size must be at least 1, got {self.min_size}")
        if self.workers < 0:
            raise ValueError(f"--workers must be at least 0, got {self.workers}")
        if self.seeds is not None and self.seeds < 1:
            raise ValueError(f"--seeds must be at least 1, got {self.seeds}")
        if self.seed_order not in ("learned", "fixed"):
            raise ValueError(f"--seed-order must be learned or fixed, got {self.seed_order}")
        if not self.memo_mb >= 0:
            raise ValueError(f"--memo-mb must be at least 0, got {self.memo_mb}")
        if self.max_candidates is not None and self.max_candidates < 0:
            raise ValueError(f"max_candidates must be at least 0, got {self.max_candidates}")
        if self.baseline_scores is not None:
            for k, v in self.baseline_scores.items():
                try:
                    ok = int(k) == float(k) and not isinstance(v, (bool, str)) and float(v) == float(v)
                except (TypeError, ValueError):
                    ok = False
                if not ok:
                    raise ValueError(f"baseline_scores: seed {k!r} -> {v!r} is not a seed and a score")


@dataclass
class Best:
    program: str
    score: float
    size: int
    index: int                # place in enumeration order; -1: the baseline
    scores: dict              # seed (as text) -> score
    tests: int = 0            # policy tests up to it (index + 1; 0 for the baseline)
    source: str = "search"    # search | baseline


@dataclass
class SearchResult:
    game: str
    best: Best | None                  # the best policy of length <= the bound: the baseline
                                       # (if no longer) unless a candidate beat it
    stopped: str                       # exhausted | time | interrupted | candidates
    elapsed: float
    size: int                          # the length of the last candidate started
    counters: dict
    heldout: dict | None = None        # the best on held-out seeds {"seeds", "scores", "min", "mean"}
    eval: dict | None = None           # the best on the search seeds
    baseline: Best | None = None
    discoveries: list = field(default_factory=list)   # every new best of the serial order
    by_length: list = field(default_factory=list)     # best of length <= l, l = 1..max
    sizes: list = field(default_factory=list)         # nodes kept per length
    seed_means: dict = field(default_factory=dict)    # the seeds' running means at the end

    def to_json(self) -> dict:
        return _finite(asdict(self))


def _finite(x):
    """JSON has no infinities: write them as None."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


class _Producer(threading.Thread):
    """Runs the candidate stream into a bounded queue (the enumeration costs
    little next to rollouts, but a long length must not stall the workers)."""

    def __init__(self, stream, store):
        super().__init__(daemon=True, name="synth-enumerate")
        self.stream = stream
        self.store = store
        self.q: queue.Queue = queue.Queue(maxsize=PREFETCH)
        self.halt = threading.Event()

    def run(self):
        try:
            for item in self.stream:
                while not self.halt.is_set():
                    try:
                        self.q.put(item, timeout=0.2)
                        break
                    except queue.Full:
                        continue
                if self.halt.is_set():
                    return
            self.q.put(None)
        except Halted:
            return
        except BaseException as exc:  # handed to the search, which re-raises it
            self.q.put(exc)

    def end(self):
        """Stop the enumeration (within one node) and wait for the thread."""
        self.halt.set()
        self.store.stop = True
        self.join(timeout=10)


def check_seed_count(spec, n: int | None) -> None:
    """`--seeds n`, the first n evaluation seeds (GameSpec.first_seeds): a
    ValueError naming the option when the game has fewer."""
    try:
        spec.first_seeds(n or None)        # 0: every seed (SearchConfig.seeds)
    except ValueError as exc:
        raise ValueError(f"--seeds {exc}") from None


class ResumeError(ValueError):
    """A checkpoint that cannot be resumed by this search (one line)."""


def _spec_hash(spec) -> str:
    return hashlib.sha256(spec.source.encode("utf-8")).hexdigest()[:16]


def load_state(path: str | Path) -> dict:
    """A checkpoint written by `Search` (state.json); ResumeError if unreadable."""
    path = Path(path)
    try:
        state = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResumeError(f"{path}: no checkpoint to resume (run the search without --resume first)") from None
    except (OSError, ValueError) as exc:
        raise ResumeError(f"{path}: unreadable checkpoint: {exc}") from None
    if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
        raise ResumeError(f"{path}: not a version-{STATE_VERSION} search checkpoint")
    return state


def _best_from(d: dict | None) -> Best | None:
    if d is None:
        return None
    d = dict(d)
    d["score"] = -math.inf if d["score"] is None else d["score"]
    d["scores"] = {k: (-math.inf if v is None else v) for k, v in d["scores"].items()}
    return Best(**d)


def bounded_grammar(spec: SpecLike, config: SearchConfig) -> SearchGrammar:
    """The game's search grammar with the config's size bounds."""
    g = search_grammar(spec)
    return replace(g, min_length=config.min_size or g.min_length, max_length=config.max_size or g.max_length)


class CandidateSource(Protocol):
    """Where a search's candidates come from: the plain enumeration
    (`Enumeration`), a sketch's completions (`synth.sketch.SketchSource`),
    an auto sketch's phases (`synth.autosketch.AutoSketchSource`). The
    search (one scheduler: the pool, early stops, settling, checkpoints,
    records) asks it for the stream and these few facts."""
    grammar: SearchGrammar                 # its bounds are the search's (thresholds, by_length)
    matcher: Matcher                       # the enumeration's (counts in the records)
    store: Store
    filter: CandidateFilter
    bounded: bool                          # no candidate is longer than grammar.max_length

    def candidates(self, run: Search) -> Iterator[tuple[int, str, int]]:
        """(index, program, size) in stream order, from index 0; the first
        run.skip were settled before a resume (count them, do not yield them)."""
        ...

    def identity(self) -> dict:
        """What a resumed search must share with the one it continues (kept
        in the checkpoint)."""
        ...

    def fields(self, event: str, run: Search) -> dict:
        """Extra fields of a record."""
        ...

    def origin(self, index: int) -> str:
        """What made the candidate at `index` (a discovery's `source`)."""
        ...

    def result(self, run: Search, res: SearchResult) -> Any:
        """The search's result as this source's callers read it."""
        ...


class Enumeration:
    """The plain candidate source: the grammar's programs bottom-up (the
    original's BottomUp), through the antipatterns and the whole-policy
    filters."""
    bounded = True

    def __init__(self, spec: SpecLike, config: SearchConfig, grammar: SearchGrammar | None = None,
                 rules: SearchGrammar | None = None):
        """`grammar`: what is enumerated (default: the game's, with the
        config's bounds); `rules`: the grammar the antipatterns see (default:
        the same)."""
        g = bounded_grammar(spec, config) if grammar is None else grammar
        self.grammar = g
        self.matcher = Matcher(g if rules is None else rules, disabled=config.disabled, ours=config.ours,
                               enabled=config.antipatterns)
        self.store = Store(g, self.matcher, max_length=g.max_length)
        self.filter = CandidateFilter(g)

    def candidates(self, run: Search) -> Iterator[tuple[int, str, int]]:
        return self.stream(run.skip, run.c)

    def stream(self, skip: int, c: dict) -> Iterator[tuple[int, str, int]]:
        """The candidates from index 0, the first `skip` counted and not
        yielded; the enumeration's and the filters' time added to `c`."""
        st = self.store
        clock = time.perf_counter
        index = 0
        t = clock()
        for i in st.actions():
            t2 = clock()
            kept = self._accept(i)
            t3 = clock()
            c["filter_s"] += t3 - t2
            if kept is not None and index < skip:   # settled before the resume
                index += 1
                c["enum_s"] += t2 - t + clock() - t3
                t = clock()
                continue
            if kept is not None:
                item = (index, self._text(i, kept), st.length[i])
                index += 1
                c["enum_s"] += t2 - t + clock() - t3
                yield item
                t = clock()
            else:
                c["enum_s"] += t2 - t
                t = t3
        c["enum_s"] += clock() - t

    def _accept(self, i: int) -> Any:
        """Whether the store's action i is a candidate: None if not, else what
        `_text` needs (timed as filtering)."""
        return True if self.filter.reject(self.store, i) is None else None

    def _text(self, i: int, kept: Any) -> str:
        """A kept candidate's program text (built only for those yielded)."""
        return self.store.text(i)

    def identity(self) -> dict:
        return {}

    def fields(self, event: str, run: Search) -> dict:
        return {}

    def origin(self, index: int) -> str:
        return "search"

    def result(self, run: Search, res: SearchResult) -> Any:
        return res


class Search:
    def __init__(self, spec: SpecLike, config: SearchConfig, on_record: Callable[[dict], None] | None = None,
                 game_factory: GameFactory | None = None, checkpoint: str | Path | None = None,
                 resume: dict | None = None, source: CandidateSource | None = None):
        """`checkpoint`: a path (state.json) rewritten atomically as candidates
        settle, every CHECKPOINT_EVERY seconds, on each discovery and at the
        end; `resume`: such a checkpoint (`load_state`) to go on from;
        `source`: where the candidates come from (default: the plain
        enumeration, `Enumeration`)."""
        config.check()
        if game_factory is None:
            raise ValueError("a search needs a game_factory (synth imports no engine: "
                             "the engine's is beyond_grid.engines.game_from_source)")
        self.checkpoint = None if checkpoint is None else Path(checkpoint)
        self.resume_state = resume
        self.spec = spec
        self.cfg = config
        self.on_record = on_record or (lambda rec: None)
        self.game_factory = game_factory
        self.source: CandidateSource = Enumeration(spec, config) if source is None else source
        g = self.source.grammar
        if g.max_length is None and config.minutes is None and config.max_candidates is None:
            raise ValueError("a search needs an end: a time budget, a size bound or a candidate count")
        seeds = list(spec.seeds)
        check_seed_count(spec, config.seeds)
        self.seeds = seeds[: config.seeds] if config.seeds else seeds
        if not self.seeds:
            raise ValueError(f"{spec.name}: no evaluation seeds")
        # the baseline's known scores, by seed (check() vouched for the keys and values)
        self.known_baseline = None if config.baseline_scores is None else \
            {int(k): float(v) for k, v in config.baseline_scores.items()}
        if self.known_baseline is not None:
            missing = [s for s in self.seeds if s not in self.known_baseline]
            if missing:
                raise ValueError(f"baseline_scores: no score for seed {missing[0]} of {spec.name}")
        self.stats = SeedStats(self.seeds, learned=config.seed_order == "learned")
        self.baseline: Best | None = None
        self.best: Best | None = None
        self.discoveries: list[Best] = []
        self.c = dict(candidates=0, tested=0, cut=0, rollouts=0, wasted=0, frames=0, errors=0,
                      frames_simulated=0, calls_checked=0, memo_hits=0,
                      baseline_rollouts=0, worker_restarts=0, enum_s=0.0, filter_s=0.0, sim_s=0.0,
                      compile_s=0.0, cpu_s=0.0, wait_s=0.0)
        self.t0: float = time.perf_counter()
        self.frontier = 0
        self.skip = 0                   # candidates settled before a resume
        self.elapsed_before = 0.0       # the time the searches it resumes took
        self.baseline_done = False
        self.restarts = 0
        self._last_checkpoint = 0.0
        self._consistent = True
        # the loop's state (set again by run)
        self.active: dict[int, Candidate] = {}
        self.done: dict[int, Candidate] = {}
        self.next_settle = 0
        self.prefix_best: float | None = None
        self.exhausted = False
        self.stop_reason = "exhausted"
        self.max_active = 2
        self._gen: Iterator[tuple[int, str, int]] = iter(())
        self._producer: _Producer | None = None
        if resume is not None:
            self._check_resume(resume)

    # the source's enumeration: what the records and the result report
    @property
    def grammar(self) -> SearchGrammar:
        return self.source.grammar

    @property
    def matcher(self) -> Matcher:
        return self.source.matcher

    @property
    def store(self) -> Store:
        return self.source.store

    @property
    def filter(self) -> CandidateFilter:
        return self.source.filter

    # --- checkpoints ------------------------------------------------------------------
    def _check_resume(self, state: dict):
        if state.get("game") != self.spec.name:
            raise ResumeError(f"the checkpoint is a search of {state.get('game')}, not {self.spec.name}")
        if state.get("spec_hash") != _spec_hash(self.spec):
            raise ResumeError(f"{self.spec.name}: the game's spec changed since the checkpoint")
        old, new = state.get("config", {}), asdict(self.cfg)
        for k in RESUME_KEYS:
            a, b = old.get(k), new[k]
            if isinstance(a, list):
                a = tuple(a)
            if a != b:
                raise ResumeError(f"--resume: {k} is {b!r} but the checkpoint's search had {a!r}")
        for k, v in self.source.identity().items():
            if state.get(k) != v:
                raise ResumeError(f"--resume: the {k.replace('_', ' ')} is {v!r} but the checkpoint's "
                                  f"search had {state.get(k)!r}")

    def _restore(self, state: dict):
        self.skip = self.next_settle = int(state["settled"])
        self.prefix_best = state["prefix_best"]
        self.baseline = _best_from(state["baseline"])
        self.baseline_done = bool(state["baseline_done"])
        self.best = _best_from(state["best"])
        self.discoveries = [b for d in state["discoveries"] if (b := _best_from(d)) is not None]
        for k, v in state["counters"].items():
            if k in self.c:
                self.c[k] = v
        self.c["candidates"] = self.c["tested"] = self.skip
        self.frontier = int(state["frontier"])
        self.elapsed_before = float(state["elapsed"])
        self.restarts = int(state.get("restarts", 0))
        import numpy as np
        for s, (mean, n) in state["seed_stats"].items():
            seed = int(s)
            if seed in self.stats.mean:
                self.stats.mean[seed] = np.float32(mean)
                self.stats.tests[seed] = int(n)

    def state(self, final: bool = False) -> dict:
        """The checkpoint: everything settled, so that a search resumed from it
        ends as the uninterrupted one (candidates under way are run again)."""
        return _finite({
            "version": STATE_VERSION, "game": self.spec.name, "spec_hash": _spec_hash(self.spec),
            "config": asdict(self.cfg), "settled": self.next_settle, "prefix_best": self.prefix_best,
            "baseline_done": self.baseline_done,
            "baseline": None if self.baseline is None else asdict(self.baseline),
            "best": None if self.best is None else asdict(self.best),
            "discoveries": [asdict(d) for d in self.discoveries],
            "counters": dict(self.c), "frontier": self.frontier, "elapsed": round(self.elapsed(), 3),
            "restarts": self.restarts,
            "seed_stats": {str(s): [float(self.stats.mean[s]), self.stats.tests[s]] for s in self.seeds},
            "final": final, "stopped": self.stop_reason if final else None,
            **self.source.identity(),
        })

    def _save(self, final: bool = False, force: bool = False):
        if self.checkpoint is None or not self._consistent:
            return      # (interrupted while settling: the previous checkpoint stands)
        now = time.perf_counter()
        if not (final or force or now - self._last_checkpoint >= CHECKPOINT_EVERY):
            return
        self._last_checkpoint = now
        path = self.checkpoint
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(self.state(final), f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)

    # --- records ---------------------------------------------------------------
    def elapsed(self) -> float:
        return self.elapsed_before + time.perf_counter() - self.t0

    def snapshot(self) -> dict:
        c, b, st = self.c, self.best, self.store
        return {
            "elapsed": round(self.elapsed(), 3),
            "size": self.frontier,                 # the length of the latest candidate started
            "enumerating": st.current,             # the length being built (may run ahead)
            "enumerated": len(st.key),
            "considered": st.considered,
            "pruned": self.matcher.pruned,
            "pruned_by": {k: v for k, v in self.matcher.counts.items() if v},
            "candidates": c["candidates"],
            "filtered": self.filter.rejected,
            "filtered_by": {k: v for k, v in self.filter.counts.items() if v},
            "tested": c["tested"],
            "cut": c["cut"],
            "rollouts": c["rollouts"],
            "rollouts_per_test": round(c["rollouts"] / c["tested"], 4) if c["tested"] else None,
            "frames": c["frames"],
            "frames_simulated": c["frames_simulated"],
            "frames_simulated_per_test": round(c["frames_simulated"] / c["tested"], 2) if c["tested"] else None,
            "calls_checked_per_test": round(c["calls_checked"] / c["tested"], 2) if c["tested"] else None,
            "memo_hit_rate": round(c["memo_hits"] / c["rollouts"], 4) if c["rollouts"] else None,
            "errors": c["errors"],
            "best_score": None if b is None else b.score,
            "best_program": None if b is None else b.program,
            "best_size": None if b is None else b.size,
            "best_index": None if b is None else b.index,
        }

    def _emit(self, event: str, **extra):
        self.on_record(_finite({"event": event, **self.snapshot(), **extra, **self.source.fields(event, self)}))

    # --- candidates -----------------------------------------------------------------
    def _stream(self):
        """(index, program, size) of the candidates, in stream order (the source's)."""
        return self.source.candidates(self)

    def _pull(self, block: float | None = None):
        """The next candidate, or None (none now, or none left: see `exhausted`)."""
        if self.exhausted:
            return None
        cap = self.cfg.max_candidates
        if cap is not None and self.c["candidates"] >= cap:
            self.exhausted, self.stop_reason = True, "candidates"
            return None
        if self._producer is None:
            item = next(self._gen, None)
        else:
            try:
                item = self._producer.q.get(timeout=block) if block else self._producer.q.get_nowait()
            except queue.Empty:
                return None
            if isinstance(item, BaseException):
                raise item
        if item is None:
            self.exhausted = True
            return None
        self.c["candidates"] += 1
        index, program, size = item
        self.frontier = size
        cand = Candidate(index, program, size, self.stats.order())
        self.active[index] = cand
        return cand

    # --- thresholds -------------------------------------------------------------------
    def _threshold(self, cand: Candidate) -> float | None:
        """The best min-score among policies of length <= the candidate's it
        must beat: the baseline (if no longer) and the earlier candidates
        scored so far."""
        if not self.cfg.early_stop:
            return None
        t = None
        b = self.baseline
        if b is not None and cand.size >= b.size:
            t = b.score
        if self.prefix_best is not None and (t is None or self.prefix_best > t):
            t = self.prefix_best
        for idx, other in self.done.items():
            if idx < cand.index and not other.cut and (t is None or other.low > t):
                t = other.low
        return t

    def _rollout_for(self, cand: Candidate, spread: bool = False) -> Rollout | None:
        # a candidate that can be stopped runs one seed at a time (a second one
        # would be wasted if the first stops it), unless `spread`
        if cand.running and not spread and self._threshold(cand) is not None:
            return None
        seed = cand.next_seed()
        if seed is None:
            return None
        cand.running.add(seed)
        return Rollout(cand.index, cand.program, seed)

    def _next_rollout(self) -> Rollout | None:
        for cand in self.active.values():
            r = self._rollout_for(cand)
            if r is not None:
                return r
        while len(self.active) < self.max_active:
            cand = self._pull()
            if cand is None:
                break
            r = self._rollout_for(cand)
            if r is not None:
                return r
        if self.exhausted:
            # nothing new to start and a worker free: rather than idle, run
            # another seed of the open candidate closest to a full score
            for cand in sorted(self.active.values(), key=lambda c: (-len(c.scores), c.index)):
                r = self._rollout_for(cand, spread=True)
                if r is not None:
                    return r
        return None

    # --- results ----------------------------------------------------------------------
    def _absorb(self, res: RolloutResult):
        c = self.c
        if res.error is None:          # a failed rollout is counted under errors only
            c["rollouts"] += 1
            self.stats.add(res.seed, res.score)
        c["frames"] += res.frames
        c["frames_simulated"] += res.frames if res.simulated < 0 else res.simulated
        c["calls_checked"] += res.checked
        c["memo_hits"] += bool(res.hit)
        c["sim_s"] += res.sim_s
        c["compile_s"] += res.compile_s
        c["cpu_s"] += res.cpu_s
        c["wait_s"] += res.wait_s
        cand = self.active.get(res.index)
        if cand is None:        # its candidate was stopped while this rollout ran
            c["wasted"] += 1
            return
        cand.running.discard(res.seed)
        cand.rollouts += 1
        if res.error is not None:
            c["errors"] += 1
            self._emit("error", program=cand.program, index=cand.index, seed=res.seed, error=res.error)
            cand.cut, cand.cut_seed, cand.low = True, res.seed, -math.inf
        else:
            cand.scores[res.seed] = res.score
            cand.low = min(cand.low, res.score)
            t = self._threshold(cand)
            if t is not None and cand.low <= t:
                cand.cut, cand.cut_seed = True, res.seed
        if cand.finished():
            self._finish(cand)

    def _finish(self, cand: Candidate):
        del self.active[cand.index]
        self.done[cand.index] = cand
        if not cand.cut and self.cfg.early_stop:
            # later candidates in progress that can no longer beat it stop now
            # (their rollouts still running come back as waste)
            for other in list(self.active.values()):
                if other.index > cand.index and other.low <= cand.low:
                    other.cut = True
                    self._finish(other)
        self._settle()

    def _settle(self):
        """Settle finished candidates in enumeration order (see the module doc)."""
        found_any = settled = False
        self._consistent = False        # a Ctrl-C in here must not reach a checkpoint
        while self.next_settle in self.done:
            settled = True
            cand = self.done.pop(self.next_settle)
            self.next_settle += 1
            self.c["tested"] += 1
            if cand.cut:
                self.c["cut"] += 1
                continue
            t = self.prefix_best
            b = self.baseline
            if b is not None and cand.size >= b.size and (t is None or b.score > t):
                t = b.score
            if t is None or cand.low > t:
                found = Best(cand.program, cand.low, cand.size, cand.index,
                             {str(s): cand.scores[s] for s in self.seeds}, cand.index + 1,
                             self.source.origin(cand.index))
                self.discoveries.append(found)
                found_any = True
                if self.best is None or found.score > self.best.score:
                    self.best = found
                    self._emit("best", scores=found.scores, tests=found.tests)
            if self.prefix_best is None or cand.low > self.prefix_best:
                self.prefix_best = cand.low
        self._consistent = True
        if settled:
            self._save(force=found_any)

    # --- the baseline -----------------------------------------------------------------
    def _score_baseline(self, pool):
        text = (self.spec.policies or {}).get("original") if self.cfg.baseline else None
        if not text or self.baseline_done:
            return
        try:
            length = node_size(parse(text, origin=f"{self.spec.name}: policies.original"))
        except Exception as exc:
            self._emit("error", program=text, index=BASELINE, seed=None, error=f"parse: {exc}")
            return
        known = self.known_baseline
        scores: dict | None
        if known is not None:
            # deterministic scores: an earlier search's are these rollouts' results
            scores = {s: known[s] for s in self.seeds}
        else:
            scores = self._run_all(pool, text, self.seeds, BASELINE)
            self.c["baseline_rollouts"] += len(self.seeds)
        self.baseline_done = True
        if scores is None:
            self._save(force=True)
            return
        self.baseline = Best(text, min(scores.values()), length, BASELINE,
                             {str(s): scores[s] for s in self.seeds}, 0, "baseline")
        bound = self.grammar.max_length
        if bound is None or length <= bound or not self.source.bounded:
            # the best of every length from its own; one longer than the bound
            # is in no bestPolicies entry: neither a threshold nor the best
            # (unless the source's candidates may be longer than the bound too)
            self.best = self.baseline
        self._emit("baseline", program=text, score=self.baseline.score, length=length,
                   scores=self.baseline.scores)
        self._save(force=True)

    def _run_all(self, pool, program: str, seeds, index: int) -> dict | None:
        """One program on every seed, all in parallel; None after an error (recorded)."""
        for s in seeds:
            pool.submit(Rollout(index, program, s))
        got, error = {}, None
        while pool.pending():
            res = pool.next(timeout=1.0)
            self._notes(pool)
            if res is None:
                continue
            if res.error is not None and error is None:
                error = res
            got[res.seed] = res.score
        if error is not None:
            self.c["errors"] += 1
            self._emit("error", program=program, index=index, seed=error.seed, error=error.error)
            return None
        return got

    # --- the loop -----------------------------------------------------------------
    def run(self) -> Any:
        """Search to the end; the source's result (`CandidateSource.result`: a
        SearchResult for the plain enumeration)."""
        cfg = self.cfg
        self.t0 = time.perf_counter()
        # a resumed search's --minutes is this run's budget
        deadline = None if cfg.minutes is None else self.t0 + 60.0 * cfg.minutes
        self.active = {}
        self.done = {}
        self.next_settle = 0
        self.prefix_best = None
        self.exhausted = False
        self.stop_reason = "exhausted"
        if self.resume_state is not None:
            self._restore(self.resume_state)
        self._emit("start", game=self.spec.name, config=asdict(cfg), seeds=self.seeds,
                   grammar=[e.name for e in self.grammar.entries], antipatterns=self.matcher.names(),
                   unmatchable_patterns=self.matcher.unmatchable, has_use=self.grammar.has_use,
                   min_length=self.grammar.min_length, max_length=self.grammar.max_length,
                   resumed=self.resume_state is not None)
        if self.resume_state is not None:
            self._emit("resume", settled=self.skip, discoveries=len(self.discoveries),
                       seed_means={str(s): m for s, m in self.stats.means().items()})
        self._save(force=True)

        def new_pool():
            return make_pool(cfg.backend, self.spec.source, self.spec.file, cfg.workers,
                             self.game_factory, cfg.address, cfg.memo_mb)

        pool = new_pool()
        slots = max(1, pool.workers)
        self.max_active = 2 * slots
        self._gen = self._stream()
        self._producer = None
        next_snap = self.t0 + cfg.snapshot_every
        try:
            self._score_baseline(pool)
            if cfg.prefetch and not isinstance(pool, SerialPool):
                # started after the pool's forks; a replacement worker forked
                # later (synth.pool) touches nothing the thread may hold
                self._producer = _Producer(self._gen, self.store)
                self._producer.start()
            while True:
                now = time.perf_counter()
                if deadline is not None and now >= deadline:
                    self.stop_reason = "time"
                    break
                while pool.pending() < slots:
                    r = self._next_rollout()
                    if r is None:
                        break
                    pool.submit(r)
                if pool.pending() == 0:
                    if self.exhausted:
                        break
                    # the enumeration is behind: wait for it
                    wait = 0.5 if deadline is None else max(0.0, min(0.5, deadline - now))
                    if len(self.active) < self.max_active:
                        self._pull(block=wait or 0.001)
                    continue
                wait = 0.5 if deadline is None else max(0.0, min(0.5, deadline - now))
                res = pool.next(timeout=wait)
                self._notes(pool)
                if res is not None:
                    self._absorb(res)
                if time.perf_counter() >= next_snap:
                    self._emit("snapshot")
                    next_snap += cfg.snapshot_every
        except KeyboardInterrupt:
            self.stop_reason = "interrupted"
        finally:
            if self._producer is not None:
                self._producer.end()      # before any new pool forks
            self._save(final=True)
        heldout = evals = None
        if self.best is not None:
            evals = _summary(self.seeds, [self.best.scores[str(s)] for s in self.seeds])
        try:
            if self.best is not None and cfg.heldout:
                if pool.pending():
                    pool.close()
                    pool = new_pool()
                seeds = self.spec.heldout_seeds(len(self.seeds))
                got = self._run_all(pool, self.best.program, seeds, HELDOUT)
                if got is not None:
                    heldout = _summary(seeds, [got[s] for s in seeds])
        except KeyboardInterrupt:
            self.stop_reason = "interrupted"
        finally:
            pool.close()
        st = self.store
        result = SearchResult(
            self.spec.name, self.best, self.stop_reason, round(self.elapsed(), 3), self.frontier,
            dict(self.c), heldout, evals, self.baseline, list(self.discoveries), self.by_length(),
            [{"size": n, "kept": k, "actions": a} for n, (k, a) in enumerate(zip(st.built, st.goal_built)) if n],
            {str(s): m for s, m in self.stats.means().items()})
        self._save(final=True)
        timing = ("enum_s", "filter_s", "sim_s", "compile_s", "cpu_s", "wait_s")
        self._emit("end", stopped=self.stop_reason, heldout=heldout, eval=evals,
                   discoveries=len(self.discoveries),
                   timing={k: round(self.c[k], 4) for k in timing})
        return self.source.result(self, result)

    def _notes(self, pool):
        """The pool's reports (a worker died and was replaced): one record each."""
        for note in pool.notes():
            self.restarts += 1
            self.c["worker_restarts"] = self.restarts
            self._emit("worker", message=note)

    def by_length(self) -> list[dict]:
        """The original's bestPolicies: for each l up to the bound (or, short of
        it, the length reached) the best policy of length <= l: the baseline
        from its own length on, a discovery from its own, the higher
        min-score winning, the earlier on ties (the baseline first). A source
        whose candidates are not bounded by the grammar's length goes up to the
        largest found."""
        bound = self.grammar.max_length
        if self.source.bounded:
            top = max([self.frontier] + [d.size for d in self.discoveries])
            if bound is not None and (self.stop_reason == "exhausted" or top > bound):
                top = bound
        else:
            top = max([d.size for d in self.discoveries] + [self.baseline.size if self.baseline else 0])
        out = []
        for n in range(1, top + 1):
            best = None
            pool = ([self.baseline] if self.baseline and self.baseline.size <= n else [])
            pool += [d for d in self.discoveries if d.size <= n]
            for p in pool:
                if best is None or p.score > best.score:
                    best = p
            if best is not None:
                out.append({"length": n, "program": best.program, "score": best.score, "size": best.size,
                            "index": best.index, "source": best.source})
        return out


def _summary(seeds, scores) -> dict:
    return {"seeds": list(seeds), "scores": list(scores), "min": min(scores),
            "mean": round(sum(scores) / len(scores), 4)}


def search(spec: SpecLike, config: SearchConfig, on_record=None, game_factory: GameFactory | None = None,
           checkpoint: str | Path | None = None, resume: dict | None = None) -> SearchResult:
    """Run one search (see `Search`)."""
    return Search(spec, config, on_record, game_factory, checkpoint, resume).run()


__all__ = ["BASELINE", "Best", "CandidateSource", "Enumeration", "HELDOUT", "RESUME_KEYS", "ResumeError", "Search",
           "SearchConfig", "SearchResult", "bounded_grammar", "check_seed_count", "load_state", "search"]
