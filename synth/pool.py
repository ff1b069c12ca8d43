"""Worker pools that run evaluation tasks: in-process, forked processes, Ray.

All three take the same `Rollout`s and give back the same `RolloutResult`s through
one interface (`submit`, `next`, `pending`, `close`), so the search has a
single code path. Each worker owns one `Evaluator`, which builds its Game
(and so its pybullet client) inside the worker, after the fork, and reuses
its worlds for every task.

* `SerialPool`: evaluates in the calling process (tests, `--workers 0`).
* `ForkPool`: one forked process per worker, fed through queues.
* `RayPool`: one Ray actor per worker, on a local Ray instance started here
  or on an existing cluster (`address`); needs the `cluster` extra.

`game_factory(spec_source, spec_file) -> game` builds each worker's game
(default: the engine's `Game`); for Ray it must be importable by name.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
from collections import deque

from synth.evaluate import Evaluator, Rollout, RolloutResult


class PoolError(RuntimeError):
    """A worker pool cannot run (a worker died, Ray is missing)."""


class SerialPool:
    def __init__(self, spec_source: str, spec_file: str, game_factory=None):
        self.workers = 1
        self.evaluator = Evaluator(spec_source, spec_file, game_factory)
        self._tasks: deque[Rollout] = deque()

    def submit(self, task: Rollout):
        self._tasks.append(task)

    def pending(self) -> int:
        return len(self._tasks)

    def next(self, timeout: float | None = None) -> RolloutResult | None:
        if not self._tasks:
            return None
        return self.evaluator.rollout(self._tasks.popleft())

    def close(self):
        self._tasks.clear()
        self.evaluator.close()


def _fork_worker(spec_source, spec_file, game_factory, tasks, results):
    # Ctrl-C is the parent's to handle: it ends the search and then the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    ev = Evaluator(spec_source, spec_file, game_factory)
    while True:
        try:
            task = tasks.get(timeout=1.0)
        except queue.Empty:
            if os.getppid() != parent:      # the search died without closing us
                break
            continue
        if task is None:
            break
        results.put(ev.rollout(task))
    ev.close()


class ForkPool:
    def __init__(self, spec_source: str, spec_file: str, workers: int, game_factory=None):
        if workers < 1:
            raise ValueError("a fork pool needs at least one worker")
        ctx = mp.get_context("fork")
        self.workers = workers
        self._tasks = ctx.Queue()
        self._results = ctx.Queue()
        self._pending = 0
        self._procs = [ctx.Process(target=_fork_worker, daemon=True, name=f"synth-worker-{i}",
                                   args=(spec_source, spec_file, game_factory, self._tasks, self._results))
                       for i in range(workers)]
        for p in self._procs:
            p.start()

    def submit(self, task: Rollout):
        self._tasks.put(task)
        self._pending += 1

    def pending(self) -> int:
        return self._pending

    def next(self, timeout: float | None = None) -> RolloutResult | None:
        if not self._pending:
            return None
        try:
            out = self._results.get(timeout=timeout)
        except queue.Empty:
            dead = [p.name for p in self._procs if not p.is_alive()]
            if dead:
                raise PoolError(f"worker(s) {', '.join(dead)} died") from None
            return None
        self._pending -= 1
        return out

    def close(self):
        """Stop the workers now; unfinished tasks are dropped."""
        for p in self._procs:
            if p.is_alive():
                p.terminate()
        for p in self._procs:
            p.join(timeout=5)
        for q in (self._tasks, self._results):
            q.cancel_join_thread()
            q.close()
        self._pending = 0
        self._procs = []


class _RayWorker:
    """A Ray actor: one Evaluator in its own process."""

    def __init__(self, spec_source, spec_file, game_factory):
        self.ev = Evaluator(spec_source, spec_file, game_factory)

    def rollout(self, task):
        return self.ev.rollout(task)


class RayPool:
    def __init__(self, spec_source: str, spec_file: str, workers: int, game_factory=None,
                 address: str | None = None):
        try:
            import ray
        except ImportError:
            raise PoolError("--backend ray needs Ray: pip install 'beyond-grid[cluster]'") from None
        if workers < 1:
            raise ValueError("a Ray pool needs at least one worker")
        self.ray = ray
        self.workers = workers
        self._owns = not ray.is_initialized()
        if self._owns:
            kw = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
            if address is None:
                # a private local instance sized to the workers; the driver's
                # directory on the workers' path, as for a checkout
                kw.update(num_cpus=workers, runtime_env={"env_vars": {"PYTHONPATH": _pythonpath()}})
            else:
                kw.update(address=address)
            ray.init(**kw)
        actor = ray.remote(num_cpus=1)(_RayWorker)
        self._actors = [actor.remote(spec_source, spec_file, game_factory) for _ in range(workers)]
        self._load = [0] * workers
        self._inflight: dict = {}

    def submit(self, task: Rollout):
        i = min(range(self.workers), key=self._load.__getitem__)
        ref = self._actors[i].rollout.remote(task)
        self._inflight[ref] = i
        self._load[i] += 1

    def pending(self) -> int:
        return len(self._inflight)

    def next(self, timeout: float | None = None) -> RolloutResult | None:
        if not self._inflight:
            return None
        ready, _ = self.ray.wait(list(self._inflight), num_returns=1, timeout=timeout)
        if not ready:
            return None
        ref = ready[0]
        self._load[self._inflight.pop(ref)] -= 1
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayError as exc:
            raise PoolError(f"a Ray worker failed: {exc}") from None

    def close(self):
        for a in self._actors:
            self.ray.kill(a)
        self._actors = []
        self._inflight.clear()
        if self._owns:
            self.ray.shutdown()


def _pythonpath() -> str:
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    old = os.environ.get("PYTHONPATH")
    return here if not old else here + os.pathsep + old


BACKENDS = ("local", "ray", "serial")


def make_pool(backend: str, spec_source: str, spec_file: str, workers: int, game_factory=None,
              address: str | None = None):
    """A pool of `workers` for `backend`: local (forked processes; 0 workers
    means in-process), ray, or serial (in-process)."""
    if backend == "serial" or (backend == "local" and workers == 0):
        return SerialPool(spec_source, spec_file, game_factory)
    if backend == "local":
        return ForkPool(spec_source, spec_file, workers, game_factory)
    if backend == "ray":
        return RayPool(spec_source, spec_file, workers, game_factory, address)
    raise ValueError(f"unknown backend '{backend}' (one of {', '.join(BACKENDS)})")


__all__ = ["BACKENDS", "ForkPool", "PoolError", "RayPool", "SerialPool", "make_pool"]
