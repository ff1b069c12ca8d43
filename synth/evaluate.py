"""Scoring candidates: the minimum over seeds, with early termination.

A candidate's score is the minimum of its rollout scores over the game's
evaluation seeds (paper section 3.2). The unit of work is one rollout (one
candidate, one seed), so that the seeds of one candidate can run on several
workers, and every rollout is handed out with the freshest best score.

A candidate stops as soon as it cannot beat the best so far: its running
minimum is below the best's score, or equal to it while the best came
earlier in enumeration order (the earlier of two equal programs wins). Where
the game declares a true bound on reward per frame, a rollout also stops once
even that much reward every remaining frame could not keep the candidate in
the race. Neither ever stops a candidate that could still win, so the
program found is exactly the one full evaluation would give (tested): the
earliest candidate of the highest score.

Which seed a candidate runs next is learned by the search (`SeedOrder`).

The `Evaluator` runs inside a worker: it builds its own `Game` from the spec
text on first use (after any fork, so each process connects its own pybullet
client) and reuses its worlds and compiled programs for every rollout.
"""
from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

COMPILED_CACHE = 64     # programs kept compiled per worker


@dataclass(frozen=True)
class Rollout:
    index: int                       # the candidate's place in enumeration order
    program: str                     # canonical text
    seed: int
    threshold: float | None = None   # the rollout may stop once it cannot keep
    strict: bool = False             # the candidate above this (strict: tie allowed)


@dataclass
class RolloutResult:
    index: int
    seed: int
    score: float          # the score, or, when stopped early, an upper bound on it
    done: bool            # ran to its end (score exact)
    frames: int = 0
    compile_s: float = 0.0
    sim_s: float = 0.0
    cpu_s: float = 0.0    # this process's CPU time for it (wall time suffers from other load)
    wait_s: float = 0.0   # the worker's idle time before it (waiting for this task)
    error: str | None = None


def _hopeless(spec, threshold: float, strict: bool):
    """A per-frame test: even the most reward the spec's bound allows in the
    remaining frames would not keep the candidate in the race."""
    def hopeless(ep) -> bool:
        best_case = ep.score + spec.max_future_reward(ep.frames_limit - ep.frame)
        return best_case < threshold if strict else best_case <= threshold
    return hopeless


def out_of_race(low: float, best_score: float, index: int, best_index: int) -> bool:
    """Whether a candidate whose score is at most `low` can no longer become
    the best: the best is higher, or equal and earlier in enumeration order."""
    return low < best_score or (low == best_score and best_index < index)


class Evaluator:
    """Runs rollouts for one game; `bound_stop` enables the in-rollout stop."""

    def __init__(self, spec_source: str, spec_file: str, bound_stop: bool = True):
        self.spec_source = spec_source
        self.spec_file = spec_file
        self.bound_stop = bound_stop
        self._game = None
        self._compiled: OrderedDict = OrderedDict()
        self._idle_since = time.perf_counter()

    @property
    def game(self):
        if self._game is None:
            # imported here: a process that only enumerates never loads pybullet
            from beyond_grid.game import Game
            from beyond_grid.spec import parse_spec
            self._game = Game(parse_spec(self.spec_source, self.spec_file))
        return self._game

    def _policy(self, program: str):
        pol = self._compiled.get(program)
        if pol is None:
            pol = self._compiled[program] = self.game.compile(program, origin="candidate")
            if len(self._compiled) > COMPILED_CACHE:
                self._compiled.popitem(last=False)
        else:
            self._compiled.move_to_end(program)
        return pol

    def rollout(self, task: Rollout) -> RolloutResult:
        out = RolloutResult(task.index, task.seed, -math.inf, False)
        c0 = time.process_time()
        t0 = time.perf_counter()
        out.wait_s = t0 - self._idle_since
        try:
            return self._run(task, out, c0, t0)
        finally:
            self._idle_since = time.perf_counter()

    def _run(self, task: Rollout, out: RolloutResult, c0: float, t0: float) -> RolloutResult:
        game = self.game
        try:
            policy = self._policy(task.program)
        except Exception as exc:  # the enumerator produced something the DSL rejects: report it
            out.error = f"compile: {exc}"
            return out
        t1 = time.perf_counter()
        out.compile_s = t1 - t0
        bounded = self.bound_stop and game.spec.reward_bound is not None
        hopeless = None
        if task.threshold is not None and bounded:
            hopeless = _hopeless(game.spec, task.threshold, task.strict)
        try:
            ep = game.episode(task.seed, policy)
            ep.stop_frozen = True          # ends, with the same score, once nothing can change
            score = ep.run(hopeless)
        except Exception as exc:  # an engine failure on one candidate must not end the search
            out.error = f"rollout: {type(exc).__name__}: {exc}"
            out.sim_s = time.perf_counter() - t1
            out.cpu_s = time.process_time() - c0
            return out
        out.sim_s = time.perf_counter() - t1
        out.cpu_s = time.process_time() - c0
        out.frames = ep.frame
        out.done = ep.done
        out.score = score if ep.done else score + game.spec.max_future_reward(ep.frames_limit - ep.frame)
        return out

    def close(self):
        if self._game is not None:
            self._game.close()
            self._game = None


@dataclass
class Candidate:
    """The search's record of one candidate being scored."""
    index: int
    program: str
    size: int
    scores: dict = field(default_factory=dict)   # seed -> exact score
    running: set = field(default_factory=set)    # seeds in flight
    low: float = math.inf                        # running minimum (or bound on it)
    cut: bool = False
    cut_seed: int | None = None
    rollouts: int = 0

    def next_seed(self, order) -> int | None:
        for s in order:
            if s not in self.scores and s not in self.running:
                return s
        return None

    def finished(self, n_seeds: int) -> bool:
        return self.cut or (len(self.scores) == n_seeds and not self.running)


class SeedOrder:
    """The order in which candidates try the seeds. Learned: ascending by the
    best program's score on each seed (a program that must beat the best has
    to beat it where it is weakest), then by how many candidates each seed has
    stopped, then seed order. Fixed: the seeds as given."""

    def __init__(self, seeds, learned: bool = True):
        self.seeds = tuple(seeds)
        self.learned = learned
        self.kills = {s: 0 for s in self.seeds}
        self.best_scores: dict = {}
        self._pos = {s: i for i, s in enumerate(self.seeds)}
        self._order = self.seeds

    def order(self) -> tuple[int, ...]:
        return self._order

    def killed(self, seed: int):
        self.kills[seed] += 1
        self._resort()

    def new_best(self, scores: dict):
        self.best_scores = dict(scores)
        self._resort()

    def _resort(self):
        if self.learned:
            self._order = tuple(sorted(self.seeds, key=lambda s: (
                self.best_scores.get(s, 0.0), -self.kills[s], self._pos[s])))


__all__ = ["Candidate", "Evaluator", "Rollout", "RolloutResult", "SeedOrder", "out_of_race"]
