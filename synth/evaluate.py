"""Scoring: one rollout is one candidate on one seed, played to the game's
end (the frame limit, or no player left) as the original does: nothing
stops a rollout early. A candidate's score is the minimum over the seeds.

The `Evaluator` runs inside a worker: it builds its own game from the spec
text on first use (after any fork, so each process opens its own physics
client) and keeps a few compiled programs. With `memo_mb > 0` and a game
that offers one (`game.memo(max_mb)`, the engine's beyond_grid.memo), a
rollout goes through the worker's behavioural memo: the same score, bit for
bit, often without simulating a frame.

`SeedStats` is the original's seed ordering: every rollout's score updates
its seed's running mean (in float32, as the original's floats); a candidate
takes its seeds in ascending order of those means, seeds never run counting
-1000, ties to the lower index: hardest seeds first.
"""
from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from synth.protocol import GameFactory, GameLike, MemoLike

COMPILED_CACHE = 64     # programs kept compiled per worker
UNTESTED = -1000.0      # a seed's mean before its first rollout


@dataclass(frozen=True)
class Rollout:
    index: int        # the candidate's place in enumeration order (-1: the baseline, -2: held out)
    program: str      # its text
    seed: int


@dataclass
class RolloutResult:
    index: int
    seed: int
    score: float
    frames: int = 0
    simulated: int = -1   # frames actually simulated (-1: all of `frames`)
    checked: int = 0      # recorded policy calls the memo compared it with
    hit: bool = False     # the memo gave its score without simulating a frame
    compile_s: float = 0.0
    sim_s: float = 0.0
    cpu_s: float = 0.0    # this process's CPU time for it
    wait_s: float = 0.0   # the worker's idle time before it
    error: str | None = None


class Evaluator:
    """Runs rollouts for one game; `game_factory(source, file)` builds it
    (`synth.protocol.GameFactory`; the engine's is
    `beyond_grid.engines.game_from_source`)."""

    def __init__(self, spec_source: str, spec_file: str, game_factory: GameFactory | None,
                 memo_mb: float = 0.0):
        if game_factory is None:
            raise ValueError("an evaluator needs a game factory (synth imports no engine)")
        self.spec_source = spec_source
        self.spec_file = spec_file
        self.factory = game_factory
        self._game: GameLike | None = None
        self._compiled: OrderedDict = OrderedDict()
        self.memo_mb = float(memo_mb)
        self._memo: MemoLike | None = None
        self._idle_since = time.perf_counter()

    @property
    def game(self) -> GameLike:
        if self._game is None:
            self._game = self.factory(self.spec_source, self.spec_file)
        return self._game

    def _policy(self, program: str):
        pol = self._compiled.get(program)
        if pol is None:
            pol = self._compiled[program] = self.game.compile(program)
            if len(self._compiled) > COMPILED_CACHE:
                self._compiled.popitem(last=False)
        else:
            self._compiled.move_to_end(program)
        return pol

    def rollout(self, task: Rollout) -> RolloutResult:
        out = RolloutResult(task.index, task.seed, -math.inf)
        c0 = time.process_time()
        t0 = time.perf_counter()
        out.wait_s = t0 - self._idle_since
        try:
            game = self.game
            try:
                policy = self._policy(task.program)
            except Exception as exc:  # a program the DSL refuses: report it, the search goes on
                out.error = f"compile: {type(exc).__name__}: {exc}"
                return out
            t1 = time.perf_counter()
            out.compile_s = t1 - t0
            try:
                got = None
                if self.memo_mb > 0.0:
                    if self._memo is None:
                        self._memo = game.memo(self.memo_mb)
                    if self._memo is not None:
                        got = self._memo.run(task.seed, policy)
                if got is not None:
                    out.score = float(got.score)
                    out.frames = int(got.frames)
                    out.simulated = int(got.simulated)
                    out.checked = int(got.checked)
                    out.hit = bool(got.hit)
                else:
                    ep = game.episode(task.seed, policy)
                    out.score = float(ep.run())
                    out.frames = int(ep.frame)
                    out.simulated = out.frames - int(ep.jumped)
            except Exception as exc:  # an engine failure on one candidate must not end the search
                out.error = f"rollout: {type(exc).__name__}: {exc}"
                out.score = -math.inf
            out.sim_s = time.perf_counter() - t1
            return out
        finally:
            out.cpu_s = time.process_time() - c0
            self._idle_since = time.perf_counter()

    def close(self):
        self._memo = None
        if self._game is not None:
            self._game.close()
            self._game = None


class SeedStats:
    """Running mean score per seed over every candidate rollout, and the
    hardest-first order they give (the original's seedScores/compareSeeds).
    `learned=False`: always the seeds as given."""

    def __init__(self, seeds, learned: bool = True):
        self.seeds = tuple(seeds)
        self.learned = learned
        self.pos = {s: i for i, s in enumerate(self.seeds)}
        self.mean = {s: np.float32(UNTESTED) for s in self.seeds}
        self.tests = {s: 0 for s in self.seeds}

    def add(self, seed: int, score: float):
        n = self.tests[seed]
        self.tests[seed] = n + 1
        f32 = np.float32
        with np.errstate(all="ignore"):
            self.mean[seed] = f32((self.mean[seed] * f32(n) + f32(score)) / f32(n + 1))

    def order(self) -> tuple[int, ...]:
        if not self.learned:
            return self.seeds
        return tuple(sorted(self.seeds, key=lambda s: (float(self.mean[s]), self.pos[s])))

    def means(self) -> dict:
        return {s: float(self.mean[s]) for s in self.seeds}


@dataclass
class Candidate:
    """The search's record of one candidate being scored."""
    index: int
    program: str
    size: int
    order: tuple                                 # its seeds, hardest first when it started
    scores: dict = field(default_factory=dict)   # seed -> score
    running: set = field(default_factory=set)    # seeds in flight
    low: float = math.inf                        # running minimum
    cut: bool = False
    cut_seed: int | None = None
    rollouts: int = 0

    def next_seed(self) -> int | None:
        for s in self.order:
            if s not in self.scores and s not in self.running:
                return s
        return None

    def finished(self) -> bool:
        return self.cut or (len(self.scores) == len(self.order) and not self.running)

    @property
    def score(self) -> float:
        """Its min-score: the minimum over the seeds; -inf if it was cut (the
        seeds it never ran count -inf, as the original's)."""
        return -math.inf if self.cut else self.low


__all__ = ["Candidate", "Evaluator", "Rollout", "RolloutResult", "SeedStats", "UNTESTED"]
