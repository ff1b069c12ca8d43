"""Bottom-up policy search: enumerate, prune, filter, evaluate in parallel.

    enumerator (grammar + antipatterns) -> candidate actions by size
      -> static filter -> rollouts (one candidate, one seed; hardest seeds
         first; each with the best score at that moment)
      -> worker pool -> results -> best program, history records

Workers are kept busy with rollouts of the earliest candidates in
enumeration order (a few candidates are open at a time). A candidate stops as
soon as it cannot beat the best (`synth.evaluate`). The best is the highest
exact score, ties going to the earliest candidate: the same program for any
backend and worker count, since the earliest candidate with the top score is
never stopped, whatever the timing.

Everything a table or figure needs goes to `on_record` as dicts (the
history): a start record, one per new best, periodic snapshots, errors, an
end record. Writing them is `synth.record`'s job.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

from dsl.syntax import to_text
from synth.antipatterns import ANTIPATTERNS
from synth.enumerate import Enumerator, Grammar
from synth.evaluate import Candidate, Rollout, RolloutResult, SeedOrder, out_of_race
from synth.filter import StaticFilter
from synth.patterns import AntipatternSet
from synth.pool import make_pool

@dataclass
class SearchConfig:
    minutes: float | None = None        # time budget (None: until the candidates run out)
    max_size: int | None = None         # size bound (None: none)
    workers: int = 1
    backend: str = "local"              # local | ray | serial
    address: str | None = None          # Ray cluster address
    seeds: int | None = None            # use the first N evaluation seeds (None: all)
    seed_order: str = "learned"         # learned | fixed
    disabled: tuple[str, ...] = ()      # antipatterns switched off
    antipatterns: bool = True           # False: none at all
    bound_stop: bool = True             # stop rollouts by the spec's reward bound
    early_stop: bool = True             # False: every candidate runs every seed (for checking)
    heldout: bool = True                # score the best on held-out seeds at the end
    snapshot_every: float = 10.0        # seconds between snapshot records
    max_candidates: int | None = None   # stop after this many candidates (benchmarks)

    def check(self):
        if self.minutes is not None and not self.minutes > 0:
            raise ValueError(f"--minutes must be positive, got {self.minutes}")
        if self.max_size is not None and self.max_size < 1:
            raise ValueError(f"--max-size must be at least 1, got {self.max_size}")
        if self.workers < 0:
            raise ValueError(f"--workers must be at least 0, got {self.workers}")
        if self.seeds is not None and self.seeds < 1:
            raise ValueError(f"--seeds must be at least 1, got {self.seeds}")
        if self.seed_order not in ("learned", "fixed"):
            raise ValueError(f"--seed-order must be learned or fixed, got {self.seed_order}")
        if self.minutes is None and self.max_size is None and self.max_candidates is None:
            raise ValueError("a search needs an end: a time budget, a size bound or a candidate count")


@dataclass
class Best:
    program: str
    score: float
    size: int
    index: int
    scores: dict


@dataclass
class SearchResult:
    game: str
    best: Best | None
    stopped: str                       # exhausted | time | interrupted | candidates
    elapsed: float
    size: int                          # the size being enumerated when it stopped
    counters: dict
    heldout: dict | None = None        # {"seeds", "scores", "min", "mean"}
    eval: dict | None = None           # the best's scores on the search seeds
    sizes: list = field(default_factory=list)

    def to_json(self) -> dict:
        d = asdict(self)
        return _finite(d)


def _finite(x):
    """JSON has no infinities: write them as None."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


class Search:
    def __init__(self, spec, config: SearchConfig, on_record: Callable[[dict], None] | None = None):
        config.check()
        self.spec = spec
        self.cfg = config
        self.on_record = on_record or (lambda rec: None)
        facts = {"has_use": spec.has_use}
        patterns = list(ANTIPATTERNS if config.antipatterns else ())
        self.ap = AntipatternSet(patterns, disabled=config.disabled if config.antipatterns else (),
                                 facts=facts)
        self.enum = Enumerator(Grammar.of(spec.signature()), self.ap)
        self.filter = StaticFilter(spec.has_use)
        self.seeds = spec.eval_seeds[: config.seeds] if config.seeds else spec.eval_seeds
        self.order = SeedOrder(self.seeds, learned=config.seed_order == "learned")
        self.best: Best | None = None
        self.c = dict(candidates=0, tested=0, cut=0, rollouts=0, wasted=0, frames=0, errors=0,
                      enum_s=0.0, filter_s=0.0, sim_s=0.0, compile_s=0.0, cpu_s=0.0, wait_s=0.0)
        self.t0 = None

    # --- records ---------------------------------------------------------------
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def snapshot(self) -> dict:
        c = self.c
        b = self.best
        return {
            "elapsed": round(self.elapsed(), 3),
            "size": self.enum.current,
            "enumerated": sum(self.enum.built) + self._partial_level(),
            "considered": self.enum.considered,
            "pruned": self.ap.pruned,
            "pruned_by": {k: v for k, v in self.ap.counts.items() if v},
            "candidates": c["candidates"],
            "filtered": self.filter.rejected,
            "filtered_by": dict(self.filter.counts),
            "tested": c["tested"],
            "cut": c["cut"],
            "rollouts": c["rollouts"],
            "rollouts_per_test": round(c["rollouts"] / c["tested"], 4) if c["tested"] else None,
            "frames": c["frames"],
            "errors": c["errors"],
            "best_score": None if b is None else b.score,
            "best_program": None if b is None else b.program,
            "best_size": None if b is None else b.size,
            "best_index": None if b is None else b.index,
        }

    def _partial_level(self) -> int:
        # expressions of the size being built (not yet in `built`)
        n = self.enum.size + 1
        return sum(len(lst[n]) for lst in self.enum.bank.values() if len(lst) > n)

    def _emit(self, event: str, **extra):
        rec = {"event": event, **self.snapshot(), **extra}
        self.on_record(_finite(rec))

    # --- the loop -----------------------------------------------------------------
    def _candidates(self):
        """(index, node) of candidates that pass the static filter, timed."""
        clock = time.perf_counter
        it = self.enum.candidates(self.cfg.max_size)
        index = 0
        while True:
            t = clock()
            node = next(it, None)
            t2 = clock()
            self.c["enum_s"] += t2 - t
            if node is None:
                return
            rejected = self.filter.reject(node)
            self.c["filter_s"] += clock() - t2
            if rejected is not None:
                continue
            self.c["candidates"] += 1
            yield index, node
            index += 1

    # --- scheduling ---------------------------------------------------------------
    def _threshold(self, cand: Candidate) -> tuple[float | None, bool]:
        b = self.best
        if b is None or not self.cfg.early_stop:
            return None, False
        return b.score, b.index > cand.index

    def _rollout_for(self, cand: Candidate, spread: bool = False) -> Rollout | None:
        # one rollout at a time per candidate once it can be cut (a second one
        # would be wasted if the first cuts it), unless `spread`; before any
        # best exists none can be cut, so its seeds spread over every free worker
        if cand.running and self.best is not None and self.cfg.early_stop and not spread:
            return None
        seed = cand.next_seed(self.order.order())
        if seed is None:
            return None
        cand.running.add(seed)
        t, strict = self._threshold(cand)
        return Rollout(cand.index, cand.program, seed, t, strict)

    def _next_rollout(self) -> Rollout | None:
        for cand in self.active.values():
            r = self._rollout_for(cand)
            if r is not None:
                return r
        while not self.exhausted and len(self.active) < self.max_active:
            if self.cfg.max_candidates is not None and self.c["candidates"] >= self.cfg.max_candidates:
                self.exhausted, self.stop_reason = True, "candidates"
                break
            item = next(self.cands, None)
            if item is None:
                self.exhausted = True
                break
            index, node = item
            cand = self.active[index] = Candidate(index, to_text(node), node.size)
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

    def _absorb(self, res: RolloutResult):
        c = self.c
        c["rollouts"] += 1
        c["frames"] += res.frames
        c["sim_s"] += res.sim_s
        c["compile_s"] += res.compile_s
        c["cpu_s"] += res.cpu_s
        c["wait_s"] += res.wait_s
        cand = self.active.get(res.index)
        if cand is None:        # its candidate was cut while this rollout ran
            c["wasted"] += 1
            return
        cand.running.discard(res.seed)
        cand.rollouts += 1
        if res.error is not None:
            c["errors"] += 1
            self._emit("error", program=cand.program, index=cand.index, seed=res.seed, error=res.error)
            cand.cut, cand.low = True, -math.inf
        else:
            if res.done:
                cand.scores[res.seed] = res.score
            cand.low = min(cand.low, res.score)
            b = self.best
            if (not res.done or (b is not None and self.cfg.early_stop
                                 and out_of_race(cand.low, b.score, cand.index, b.index))):
                cand.cut, cand.cut_seed = True, res.seed
                self.order.killed(res.seed)
        if cand.finished(len(self.seeds)):
            self._finish(cand)

    def _finish(self, cand: Candidate):
        del self.active[cand.index]
        self.c["tested"] += 1
        if cand.cut:
            self.c["cut"] += 1
            return
        b = self.best
        if b is None or not out_of_race(cand.low, b.score, cand.index, b.index):
            self.best = Best(cand.program, cand.low, cand.size, cand.index,
                             {str(s): cand.scores[s] for s in self.seeds})
            self.order.new_best(cand.scores)
            self._emit("best", scores=self.best.scores)
            # candidates in progress that can no longer win stop now
            # (their rollouts still running come back as waste)
            for other in list(self.active.values()):
                if self.cfg.early_stop and out_of_race(other.low, cand.low, other.index, cand.index):
                    other.cut = True
                    self._finish(other)

    def run(self) -> SearchResult:
        cfg = self.cfg
        self.t0 = time.perf_counter()
        deadline = None if cfg.minutes is None else self.t0 + 60.0 * cfg.minutes
        self._emit("start", game=self.spec.name, config=asdict(cfg), seeds=self.seeds,
                   antipatterns=self.ap.names(), has_use=self.spec.has_use,
                   reward_per_frame=self.spec.reward_per_frame)
        def new_pool():
            return make_pool(cfg.backend, self.spec.source, self.spec.file, cfg.workers, cfg.bound_stop,
                             cfg.address)
        pool = new_pool()
        slots = max(1, pool.workers)
        self.max_active = 2 * slots
        self.active: dict[int, Candidate] = {}
        self.cands = self._candidates()
        self.exhausted = False
        self.stop_reason = "exhausted"
        next_snap = self.t0 + cfg.snapshot_every
        try:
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
                    break
                wait = 0.5 if deadline is None else max(0.0, min(0.5, deadline - now))
                res = pool.next(timeout=wait)
                if res is not None:
                    self._absorb(res)
                if time.perf_counter() >= next_snap:
                    self._emit("snapshot")
                    next_snap += cfg.snapshot_every
        except KeyboardInterrupt:
            self.stop_reason = "interrupted"
        heldout = None
        evals = None
        if self.best is not None:
            evals = _summary(self.seeds, [self.best.scores[str(s)] for s in self.seeds])
        try:
            if self.best is not None and cfg.heldout:
                if pool.pending():
                    pool.close()
                    pool = new_pool()
                heldout = self._score_heldout(pool)
        except KeyboardInterrupt:
            self.stop_reason = "interrupted"
        finally:
            pool.close()
        result = SearchResult(self.spec.name, self.best, self.stop_reason, round(self.elapsed(), 3),
                              self.enum.current, dict(self.c), heldout, evals,
                              [{"size": n, "kept": k, "actions": a}
                               for n, (k, a) in enumerate(zip(self.enum.built, self.enum.goal_built)) if n])
        timing = ("enum_s", "filter_s", "sim_s", "compile_s", "cpu_s", "wait_s")
        self._emit("end", stopped=self.stop_reason, heldout=heldout, eval=evals,
                   timing={k: round(self.c[k], 4) for k in timing})
        return result

    def _score_heldout(self, pool) -> dict:
        """The best program on seeds the search never used, all in parallel."""
        seeds = self.spec.heldout_seeds(len(self.seeds))
        for s in seeds:
            pool.submit(Rollout(-1, self.best.program, s))
        got = {}
        while pool.pending():
            res = pool.next(timeout=1.0)
            if res is None:
                continue
            if res.error is not None:
                raise RuntimeError(f"held-out rollout failed: {res.error}")
            got[res.seed] = res.score
        return _summary(seeds, [got[s] for s in seeds])


def _summary(seeds, scores) -> dict:
    return {"seeds": list(seeds), "scores": list(scores), "min": min(scores),
            "mean": round(sum(scores) / len(scores), 4)}


def search(spec, config: SearchConfig, on_record=None) -> SearchResult:
    """Run one search (see `Search`)."""
    return Search(spec, config, on_record).run()


__all__ = ["Best", "Search", "SearchConfig", "SearchResult", "search"]
