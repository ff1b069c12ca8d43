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

import math
import multiprocessing as mp
import os
import signal
from collections import deque
from multiprocessing.connection import wait
from typing import Any

from synth.evaluate import Evaluator, Rollout, RolloutResult


class PoolError(RuntimeError):
    """A worker pool cannot run (a worker died, Ray is missing)."""


class SerialPool:
    def __init__(self, spec_source: str, spec_file: str, game_factory=None, memo_mb: float = 0.0):
        self.workers = 1
        self.evaluator = Evaluator(spec_source, spec_file, game_factory, memo_mb)
        self._tasks: deque[Rollout] = deque()

    def submit(self, task: Rollout):
        self._tasks.append(task)

    def pending(self) -> int:
        return len(self._tasks)

    def next(self, timeout: float | None = None) -> RolloutResult | None:
        if not self._tasks:
            return None
        return self.evaluator.rollout(self._tasks.popleft())

    def notes(self) -> list[str]:
        return []

    def close(self):
        self._tasks.clear()
        self.evaluator.close()


def _fork_worker(spec_source, spec_file, game_factory, memo_mb, conn):
    # Ctrl-C is the parent's to handle: it ends the search and then the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    ev = Evaluator(spec_source, spec_file, game_factory, memo_mb)
    try:
        while True:
            if not conn.poll(1.0):
                if os.getppid() != parent:      # the search died without closing us
                    break
                continue
            try:
                task = conn.recv()
            except EOFError:
                break
            if task is None:
                break
            conn.send(ev.rollout(task))
    finally:
        ev.close()


MAX_TRIES = 3     # a rollout that has killed this many workers is reported as an error


class _Slot:
    """One worker process, its end of the pipe, and the rollout it runs."""

    def __init__(self, ctx, name, args):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_fork_worker, daemon=True, name=name, args=args + (child,))
        self.proc.start()
        child.close()
        self.task: Rollout | None = None


class ForkPool:
    """Forked worker processes, each fed one rollout at a time through its own
    pipe, so the pool knows what every worker runs: a worker that dies (killed,
    out of memory) is replaced by a fresh fork and its rollout run again
    (`notes()` says so); a rollout that kills MAX_TRIES workers comes back as
    an error."""

    def __init__(self, spec_source: str, spec_file: str, workers: int, game_factory=None,
                 memo_mb: float = 0.0):
        if workers < 1:
            raise ValueError("a fork pool needs at least one worker")
        self._ctx = mp.get_context("fork")
        self.workers = workers
        self._args = (spec_source, spec_file, game_factory, memo_mb)
        self._backlog: deque[Rollout] = deque()
        self._ready: deque[RolloutResult] = deque()
        self._tries: dict[tuple[int, int], int] = {}
        self._notes: list[str] = []
        self._pending = 0
        self._started = 0
        self._slots = [self._spawn() for _ in range(workers)]

    def _spawn(self) -> _Slot:
        slot = _Slot(self._ctx, f"synth-worker-{self._started}", self._args)
        self._started += 1
        return slot

    def pids(self) -> list[int]:
        """The workers' process ids (tests kill one)."""
        return [s.proc.pid for s in self._slots if s.proc.pid is not None]

    def notes(self) -> list[str]:
        out, self._notes = self._notes, []
        return out

    def submit(self, task: Rollout):
        self._backlog.append(task)
        self._pending += 1
        self._dispatch()

    def _dispatch(self):
        for slot in self._slots:
            if not self._backlog:
                return
            if slot.task is None:
                task = self._backlog.popleft()
                try:
                    slot.conn.send(task)
                except OSError:          # it died idle: the next wait replaces it
                    self._backlog.appendleft(task)
                    continue
                slot.task = task

    def pending(self) -> int:
        return self._pending

    def _replace(self, i: int):
        slot = self._slots[i]
        task = slot.task
        slot.conn.close()
        slot.proc.join(timeout=1)
        if slot.proc.exitcode is None:      # its pipe broke but it lives on: end it
            slot.proc.kill()
            slot.proc.join(timeout=1)
        code = slot.proc.exitcode
        self._slots[i] = self._spawn()
        how = f"signal {-code}" if code is not None and code < 0 else f"exit status {code}"
        if task is None:
            self._notes.append(f"worker {slot.proc.name} (pid {slot.proc.pid}) died idle ({how}); replaced")
            return
        key = (task.index, task.seed)
        self._tries[key] = tries = self._tries.get(key, 0) + 1
        if tries >= MAX_TRIES:
            self._notes.append(f"worker {slot.proc.name} (pid {slot.proc.pid}) died ({how}) on candidate "
                               f"{task.index} seed {task.seed} for the {tries}th time; replaced, "
                               f"the rollout counts as an error")
            self._ready.append(RolloutResult(task.index, task.seed, -math.inf,
                                             error=f"worker died {tries} times ({how})"))
            return
        self._notes.append(f"worker {slot.proc.name} (pid {slot.proc.pid}) died ({how}) during candidate "
                           f"{task.index} seed {task.seed}; replaced, the rollout is run again")
        self._backlog.appendleft(task)

    def _poll(self, timeout: float | None):
        conns = {s.conn: i for i, s in enumerate(self._slots)}
        sentinels = {s.proc.sentinel: i for i, s in enumerate(self._slots)}
        ready = wait(list(conns) + list(sentinels), timeout)
        dead = set()
        for r in ready:
            if r in conns:
                i = conns[r]
                slot = self._slots[i]
                try:
                    res = slot.conn.recv()
                except Exception:                      # EOF, or a message cut short by its death
                    dead.add(i)
                    continue
                slot.task = None
                self._ready.append(res)
            else:
                i = sentinels[r]
                if not self._slots[i].conn.poll():     # its last result, if any, is read first
                    dead.add(i)
        for i in sorted(dead):
            self._replace(i)
        self._dispatch()

    def next(self, timeout: float | None = None) -> RolloutResult | None:
        if not self._pending:
            return None
        if not self._ready:
            self._dispatch()
            self._poll(timeout)
        if not self._ready:
            return None
        self._pending -= 1
        return self._ready.popleft()

    def close(self):
        """Stop the workers now; unfinished tasks are dropped."""
        for s in self._slots:
            try:
                s.conn.send(None)
            except OSError:
                pass
        for s in self._slots:
            if s.proc.is_alive():
                s.proc.terminate()
        for s in self._slots:
            s.proc.join(timeout=5)
            s.conn.close()
        self._pending = 0
        self._slots = []
        self._backlog.clear()
        self._ready.clear()


class _RayWorker:
    """A Ray actor: one Evaluator in its own process."""

    def __init__(self, spec_source, spec_file, game_factory, memo_mb=0.0):
        self.ev = Evaluator(spec_source, spec_file, game_factory, memo_mb)

    def rollout(self, task):
        return self.ev.rollout(task)


class RayPool:
    def __init__(self, spec_source: str, spec_file: str, workers: int, game_factory=None,
                 address: str | None = None, memo_mb: float = 0.0):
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
            kw: dict[str, Any] = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
            if address is None:
                # a private local instance sized to the workers; the driver's
                # directory on the workers' path, as for a checkout
                kw.update(num_cpus=workers, runtime_env={"env_vars": {"PYTHONPATH": _pythonpath()}})
            else:
                kw.update(address=address)
            ray.init(**kw)
        self._actor: Any = ray.remote(num_cpus=1)(_RayWorker)
        self._args = (spec_source, spec_file, game_factory, memo_mb)
        self._actors = [self._actor.remote(*self._args) for _ in range(workers)]
        self._load = [0] * workers
        self._inflight: dict = {}
        self._tries: dict[tuple[int, int], int] = {}
        self._notes: list[str] = []

    def notes(self) -> list[str]:
        out, self._notes = self._notes, []
        return out

    def submit(self, task: Rollout):
        i = min(range(self.workers), key=self._load.__getitem__)
        ref = self._actors[i].rollout.remote(task)
        self._inflight[ref] = (i, task)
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
        i, task = self._inflight.pop(ref)
        self._load[i] -= 1
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayActorError:
            # the actor's process died: a new actor, and the rollout again
            key = (task.index, task.seed)
            self._tries[key] = tries = self._tries.get(key, 0) + 1
            self._actors[i] = self._actor.remote(*self._args)
            if tries >= MAX_TRIES:
                self._notes.append(f"Ray worker {i} died on candidate {task.index} seed {task.seed} "
                                   f"for the {tries}th time; replaced, the rollout counts as an error")
                return RolloutResult(task.index, task.seed, -math.inf, error=f"worker died {tries} times")
            self._notes.append(f"Ray worker {i} died during candidate {task.index} seed {task.seed}; "
                               f"replaced, the rollout is run again")
            for ref2, (j, t2) in list(self._inflight.items()):
                if j == i:                  # its other queued rollouts died with it
                    del self._inflight[ref2]
                    self._load[i] -= 1
                    self.submit(t2)
            self.submit(task)
            return None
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
              address: str | None = None, memo_mb: float = 0.0):
    """A pool of `workers` for `backend`: local (forked processes; 0 workers
    means in-process), ray, or serial (in-process). memo_mb > 0: each
    worker keeps a behavioural memo of that size (synth.evaluate)."""
    if backend == "serial" or (backend == "local" and workers == 0):
        return SerialPool(spec_source, spec_file, game_factory, memo_mb)
    if backend == "local":
        return ForkPool(spec_source, spec_file, workers, game_factory, memo_mb)
    if backend == "ray":
        return RayPool(spec_source, spec_file, workers, game_factory, address, memo_mb)
    raise ValueError(f"unknown backend '{backend}' (one of {', '.join(BACKENDS)})")


__all__ = ["BACKENDS", "ForkPool", "PoolError", "RayPool", "SerialPool", "make_pool"]
