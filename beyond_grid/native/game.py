"""The native engine behind the seam: `load_game(name, engine="native")`.

`NativeGame` is the reference `beyond_grid.engine.Game` (the same spec,
levels, worlds and initial states, the same compiled policies) whose
episodes run natively: `NativeEpisode` keeps the state's arrays in a
`native.state.NativeState` and plays its frames in `native.loop` (numba),
with the policy and every game program as bytecode. Scores, states and
frame counts are the reference's, bit for bit (tests/test_native_engine.py).

Three kinds of episode stay the reference's, which gives the same results
(the native engine has no separate path for them): a traced one (replays,
the tool's event counts: the reference records branches, sensor reads and
events), one whose policy or template scripts are Python callables (the
multi-agent envs' controllers), and the behavioural memo (`memo` is None:
a native frame costs less than the memo's bookkeeping).
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np

from beyond_grid.engine import Game, State
from beyond_grid.native import loop as _loop
from beyond_grid.native import vm as _vm
from beyond_grid.native.frame import move_scratch
from beyond_grid.native.programs import link_programs
from beyond_grid.native.state import SC_SCORE, native_state, storage_types, store, template_table
from dsl.bytecode import Program, compile_bytecode
from dsl.types import Type

_HALT = Program(np.zeros(1, dtype=np.int32), np.zeros(0), Type.ACTION, 4, 1, 0, "")
_COMPILED = [False]


def ensure_compiled(announce: bool = True) -> float:
    """Compile (or load from numba's cache) the native engine's kernels by
    playing a few frames; the seconds it took. The first use on a machine
    compiles for about a minute and says so on stderr, once."""
    if _COMPILED[0]:
        return 0.0
    _COMPILED[0] = True         # (the games below are native games too)
    t0 = time.perf_counter()
    index = getattr(getattr(_loop.play, "_cache", None), "_cache_file", None)
    cold = index is None or not os.path.exists(index._index_path)
    if cold and announce:
        print("compiling the native engine, once: about a minute", file=sys.stderr, flush=True)
    from beyond_grid.registry import load_game_spec
    for name in ("ButtonCheese", "Hide"):       # a level without solid tiles and one with them
        game = NativeGame(load_game_spec(name))
        game.episode(game.spec.seeds[0], game.spec.named_policy("reference"), frames=2).run()
    return time.perf_counter() - t0


class NativeGame(Game):
    """A game whose episodes run in the native engine."""

    def __init__(self, spec, level=None):
        ensure_compiled()        # once per process, before a search forks its workers
        super().__init__(spec, level)
        self.programs = link_programs(self)        # DslError: a program the bytecode cannot hold
        self.tt = template_table(self)
        _, nslots = storage_types(self)
        self.oslots = np.zeros((len(self.T), nslots), dtype=np.bool_)
        for t in self.T:
            for sl in t.object_slots:
                self.oslots[t.index, sl] = True
        self._bytecode: dict = {}
        self._buffers: tuple | None = None

    def _program(self, fn) -> Program:
        prog = self._bytecode.get(fn)
        if prog is None:
            if len(self._bytecode) > 4096:
                self._bytecode.clear()
            env = self.spec.player_template.env(effects=False)
            prog = self._bytecode[fn] = compile_bytecode(fn.node, env, expected=Type.ACTION)
        return prog

    def buffers(self, capacity: int, solid: np.ndarray) -> tuple:
        """The loop's buffers, shared by this game's episodes (only a frame
        uses them, and one frame runs at a time): the contacts starting in
        a frame, a move's obstacles and hits (frame.move_scratch)."""
        need = (capacity * (capacity - 1) // 2 + 1, capacity, solid.size)
        if self._buffers is None or any(a < b for a, b in zip(self._buffers[0], need)):
            self._buffers = (need, np.zeros((need[0], 2), dtype=np.int64), *move_scratch(capacity, solid))
        return self._buffers[1:]

    def episode(self, seed: int, policy=None, trace=None, frames: int | None = None,
                state: State | None = None, scripts=None):
        """As `Game.episode`; native unless traced, or a program is Python."""
        fn = self._policy(policy)
        if trace is not None or scripts or (fn is not None and getattr(fn, "node", None) is None):
            return super().episode(seed, policy, trace, frames, state, scripts)
        st = self.initial_state(seed) if state is None else state
        return NativeEpisode(self, st, fn, None if fn is None else self._program(fn), frames)

    def memo(self, max_mb: float = 2048.0, frames: int | None = None):
        return None


class NativeEpisode:
    """One rollout in the native engine (`beyond_grid.protocol.EpisodeHandle`)."""

    def __init__(self, game: NativeGame, state: State, fn, program: Program | None, frames: int | None):
        self.game = game
        self.frames_limit = int(game.spec.frames if frames is None else frames)
        self.jumped = 0
        self._state = state
        self._fn = fn
        self._program = program
        self._w = None
        self._still = None
        p = game.player_index
        self._done = not any(state.tpl[o] == p for o in state.objects())

    # --- the native view, built when first needed and dropped when the state is handed out
    def _native(self):
        if self._w is None:
            g = self.game
            st = self._state
            w = native_state(g, st, g.tt, lets=g.programs.lets)
            prog = self._program or _HALT
            sc = _vm.scratch_for(max(g.programs.stack, prog.stack), st.capacity)
            gp = g.programs
            self._L = _loop.Loop(gp.code, gp.consts, gp.entry, gp.game_frame, prog.code, prog.consts,
                                 self._program is not None, g.player_index, g.uses_physics, g.oslots,
                                 sc.st, sc.bd, sc.lf, sc.lk, sc.fe, sc.cs, *g.buffers(st.capacity, w.solid))
            self._w = w
            self._still = _loop.still_for(w)
        return self._w

    @property
    def state(self) -> State:
        """The live state, complete (the native view is rebuilt from it at
        the next frame, so a caller may change it)."""
        if self._w is not None:
            store(self.game, self._state, self._w)
            self._w = None
        return self._state

    @property
    def score(self) -> float:
        return float(self._w.sc[SC_SCORE]) if self._w is not None else self._state.score

    @property
    def frame(self) -> int:
        return self._state.frame

    @property
    def done(self) -> bool:
        return self._done or self._state.frame >= self.frames_limit

    def step(self) -> float:
        """One frame (nothing once done); the frame's reward."""
        if self.done:
            return 0.0
        w = self._native()
        before = w.sc[SC_SCORE]
        f = self._state.frame
        # one frame through `play` (its only compiled copy of the frame)
        _, done, _ = _loop.play(self._L, w, self._still, f, f + 1, False)
        self._state.frame = f + 1
        self._done = bool(done)
        return float(w.sc[SC_SCORE] - before)

    def run(self, stop=None, jump: bool = True) -> float:
        """As `Episode.run`: to the end (or frame `stop`, or until `stop(episode)`)."""
        limit = self.frames_limit
        if isinstance(stop, int) and not isinstance(stop, bool):
            limit = min(limit, stop)
            stop = None
        if stop is None:
            if not self._done and self._state.frame < limit:
                w = self._native()
                frame, done, skipped = _loop.play(self._L, w, self._still, self._state.frame, limit, jump)
                self._state.frame = int(frame)
                self._done = bool(done)
                self.jumped += int(skipped)
            return self.score
        while not self._done and self._state.frame < limit:
            self.step()
            if stop(self):
                break
        return self.score

    def copy(self) -> NativeEpisode:
        """An independent episode from the same point."""
        e = NativeEpisode(self.game, self.state.copy(), self._fn, self._program, self.frames_limit)
        e._done = self._done
        return e


__all__ = ["NativeEpisode", "NativeGame", "ensure_compiled"]
