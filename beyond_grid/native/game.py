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

import sys
import time

import numpy as np

import dsl
from beyond_grid.engine import Game, Policy, State
from beyond_grid.native import cached
from beyond_grid.native import loop as _loop
from beyond_grid.native import vm as _vm
from beyond_grid.native.frame import move_scratch
from beyond_grid.native.observe import agent_step as _agent_step
from beyond_grid.native.programs import link_programs
from beyond_grid.native.state import (
    SC_SCORE,
    copy_state,
    native_state,
    storage_types,
    store,
    store_into,
    template_table,
)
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
    if not cached(_loop.play) and announce:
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
        self._starts: dict = {}
        self._stills: dict = {}

    def compile(self, program, origin: str = "policy") -> Policy:
        """As `Game.compile`, to bytecode (a `NativePolicy`): its Python
        function is built only if a reference path reads it (a traced
        episode), so a candidate costs a parse and a bytecode compile."""
        if isinstance(program, Policy) or (callable(program) and not hasattr(program, "op")):
            return super().compile(program, origin)
        node = dsl.parse(program, origin=origin) if isinstance(program, str) else program
        env = self.spec.player_template.env(effects=False)
        prog = compile_bytecode(node, env, expected=Type.ACTION, origin=origin)
        return NativePolicy(program if isinstance(program, str) else prog.text, node, origin, prog, env)

    def _program(self, policy) -> Program | None:
        """The bytecode of `policy` (text and nodes are compiled to a
        NativePolicy; a plain Policy's from its node, kept); None where it
        is a Python callable."""
        if not isinstance(policy, Policy):
            policy = self.compile(policy)
        if isinstance(policy, NativePolicy):
            return policy.program
        fn = policy.fn
        if getattr(fn, "node", None) is None:
            return None
        prog = self._bytecode.get(fn)
        if prog is None:
            if len(self._bytecode) > 4096:
                self._bytecode.clear()
            env = self.spec.player_template.env(effects=False)
            prog = self._bytecode[fn] = compile_bytecode(fn.node, env, expected=Type.ACTION)
        return prog

    def buffers(self, capacity: int, solid: np.ndarray) -> tuple:
        """The loop's buffers, shared by this game's episodes: the contacts
        starting in a frame, a move's obstacles and hits (frame.move_scratch).
        Only a frame uses them, so episodes may share them as long as no two
        frames run at once: one thread per game (the kernels release the GIL,
        and the interpreter's vm.Scratch is shared by the process too)."""
        need = (capacity * (capacity - 1) // 2 + 1, capacity, solid.size)
        have = self._buffers[0] if self._buffers is not None else (0, 0, 0)
        if any(h < n for h, n in zip(have, need)):
            cap = max(capacity, have[1])
            most = (cap * (cap - 1) // 2 + 1, cap, max(solid.size, have[2]))
            ob, hits = move_scratch(cap, np.zeros(most[2], dtype=np.bool_))
            self._buffers = (most, np.zeros((most[0], 2), dtype=np.int64), ob, hits)
        return self._buffers[1:]  # type: ignore[index]

    def still(self, w) -> _loop.Still:
        """The settled jump's memory of the frame before, for states shaped
        as `w`: shared by this game's episodes (each `play` starts it afresh,
        so only one call at a time uses it, as the buffers)."""
        key = (w.F.shape, w.I.shape, w.sto.shape, w.contact.shape, w.surf.shape)
        got = self._stills.get(key)
        if got is None:
            if len(self._stills) > 64:
                self._stills.clear()
            got = self._stills[key] = _loop.still_for(w)
        return got

    def start(self, seed: int) -> tuple:
        """(native state, whether no player is in it) at the seed's start:
        built once per seed from its initial state, then copied (copy_state)."""
        got = self._starts.get(seed)
        if got is None:
            st = self.initial_state(seed)
            p = self.player_index
            w = native_state(self, st, self.tt, lets=self.programs.lets)
            if len(self._starts) > 256:
                self._starts.clear()
            got = self._starts[seed] = (w, _no_player(st, p))
        return copy_state(got[0]), got[1]

    def episode(self, seed: int, policy=None, trace=None, frames: int | None = None,
                state: State | None = None, scripts=None):
        """As `Game.episode`; native unless traced, or a program is Python."""
        if trace is not None or scripts:
            return super().episode(seed, policy, trace, frames, state, scripts)
        prog = None if policy is None else self._program(policy)
        if policy is not None and prog is None:
            return super().episode(seed, policy, trace, frames, state, scripts)
        return NativeEpisode(self, seed, state, prog, frames)

    def agent_episode(self, seed: int, frames: int | None = None) -> NativeEpisode:
        """An episode whose first live player object takes an agent's
        actions (`NativeEpisode.act`) and whose other player objects run
        their template's script: a Gymnasium env's rollout (beyond_grid.envs)."""
        return NativeEpisode(self, seed, None, None, frames, agent=True)

    def memo(self, max_mb: float = 2048.0, frames: int | None = None):
        return None

    def trim_caches(self, keep: int) -> None:
        super().trim_caches(keep)
        for seed in list(self._starts)[: max(0, len(self._starts) - keep)]:
            del self._starts[seed]


def _no_player(state: State, player: int) -> bool:
    return not any(state.tpl[o] == player for o in state.objects())


class NativePolicy(Policy):
    """A policy compiled to bytecode (`program`); its Python function `fn`
    is compiled when first read (the reference path: a traced episode).
    Equal to another NativePolicy of the same text, node and origin."""

    def __init__(self, text: str, node, origin: str, program: Program, env):
        self.text, self.node, self.origin = text, node, origin
        self.program = program
        self._env = env
        self._fn = None

    def __eq__(self, other) -> bool:
        return (isinstance(other, NativePolicy)
                and (self.text, self.node, self.origin) == (other.text, other.node, other.origin))

    __hash__ = None  # type: ignore[assignment]  # (as Policy's: a dataclass with eq)

    def __repr__(self) -> str:
        return f"NativePolicy({self.text!r}, origin={self.origin!r})"

    @property  # type: ignore[override]
    def fn(self):
        if self._fn is None:
            self._fn = dsl.compile_expr(self.node, self._env, expected=Type.ACTION, origin=self.origin)
        return self._fn


class NativeEpisode:
    """One rollout in the native engine (`beyond_grid.protocol.EpisodeHandle`).
    From a seed's start it plays on a copy of the game's native start state
    and builds a Python `State` only when asked for one (`state`); from a
    given state, on a native view of that state's own arrays."""

    def __init__(self, game: NativeGame, seed: int, state: State | None, program: Program | None,
                 frames: int | None, agent: bool = False, start: tuple | None = None):
        self.game = game
        self.ext = _loop.no_agent()
        self.ext[_loop.EXT_ON] = float(agent)
        self.seed = seed
        self.frames_limit = int(game.spec.frames if frames is None else frames)
        self.jumped = 0
        self._program = program
        self._still = None
        self._L: _loop.Loop | None = None
        self._state = state
        if state is None:
            # start: (native state, done, frame), a copy's; else the seed's start
            self._w, self._done, self._frame = start or (*game.start(seed), 0)
            self._own = True                 # _w's arrays are its own (not a State's)
        else:
            self._w = None
            self._own = False
            self._done = _no_player(state, game.player_index)
            self._frame = state.frame

    # --- the native view, built when first needed and dropped when the state is handed out
    def _native(self):
        if self._w is None:
            st = self._state
            self._w = native_state(self.game, st, self.game.tt, lets=self.game.programs.lets)
            self._own = False
            self._frame = st.frame
        if self._L is None:
            g = self.game
            w = self._w
            prog = self._program or _HALT
            sc = _vm.scratch_for(max(g.programs.stack, prog.stack), w.alive.shape[0])
            gp = g.programs
            self._L = _loop.Loop(gp.code, gp.consts, gp.entry, gp.game_frame, prog.code, prog.consts,
                                 self._program is not None or self.ext[_loop.EXT_ON] != 0.0, g.player_index,
                                 g.uses_physics, g.oslots, sc.st, sc.bd, sc.lf, sc.lk, sc.fe, sc.cs,
                                 *g.buffers(w.alive.shape[0], w.solid), self.ext)
            self._still = g.still(w)
        return self._w

    @property
    def state(self) -> State:
        """The live state, complete (the native view is rebuilt from it at
        the next frame, so a caller may change it, its frame included)."""
        if self._state is None:
            self._state = self.game.initial_state(self.seed)
        if self._w is not None:
            (store_into if self._own else store)(self.game, self._state, self._w)
            self._state.frame = self._frame
            self._w = None
            self._L = None
        return self._state

    @property
    def score(self) -> float:
        if self._w is not None:
            return float(self._w.sc[SC_SCORE])
        assert self._state is not None        # (no native view: the state was handed out)
        return self._state.score

    @property
    def frame(self) -> int:
        if self._w is None and self._state is not None:      # handed out: the State's
            return self._state.frame
        return self._frame

    @property
    def done(self) -> bool:
        return self._done or self.frame >= self.frames_limit

    def step(self) -> float:
        """One frame (nothing once done); the frame's reward."""
        if self.done:
            return 0.0
        w = self._native()
        before = w.sc[SC_SCORE]
        f = self._frame
        # one frame through `play` (its only compiled copy of the frame)
        _, done, _ = _loop.play(self._L, w, self._still, f, f + 1, False)
        self._frame = f + 1
        self._done = bool(done)
        return float(w.sc[SC_SCORE] - before)

    def run(self, stop=None, jump: bool = True) -> float:
        """As `Episode.run`: to the end (or frame `stop`, or until `stop(episode)`)."""
        limit = self.frames_limit
        if isinstance(stop, int) and not isinstance(stop, bool):
            limit = min(limit, stop)
            stop = None
        if stop is None:
            if not self._done and self._frame < limit:
                w = self._native()
                frame, done, skipped = _loop.play(self._L, w, self._still, self._frame, limit, jump)
                self._frame = int(frame)
                self._done = bool(done)
                self.jumped += int(skipped)
            return self.score
        while not self.done and self._frame < limit:
            self.step()
            if stop(self):
                break
        return self.score

    def copy(self) -> NativeEpisode:
        """An independent episode from the same point (a copy of the native
        arrays while this one plays on its own; else of its State)."""
        agent = self.ext[_loop.EXT_ON] != 0.0
        if self._w is not None and self._own:
            e = NativeEpisode(self.game, self.seed, None, self._program, self.frames_limit, agent,
                              start=(copy_state(self._w), self._done, self._frame))
        else:
            e = NativeEpisode(self.game, self.seed, self.state.copy(), self._program, self.frames_limit, agent)
            e._done = self._done
        e.ext[:] = self.ext
        return e

    # --- an agent's episode (agent_episode) ----------------------------------------------------
    def act(self, bnf: int, use: bool, c: float, s: float, turn: bool) -> None:
        """The controlled object's action for the frames to come: bnf steps,
        use, and a turn toward its heading rotated by (c, s) (see loop.EXT_ON)."""
        x = self.ext
        x[_loop.EXT_BNF] = bnf
        x[_loop.EXT_USE] = float(use)
        x[_loop.EXT_C] = c
        x[_loop.EXT_S] = s
        x[_loop.EXT_TURN] = float(turn)

    def native_state(self):
        """The native state frames play on (read it, don't keep it: reading
        `state` hands the frames over to a State)."""
        return self._native()

    def agent_step(self, skip: int, cos: np.ndarray, sin: np.ndarray, ux: np.ndarray, uy: np.ndarray,
                   d: np.ndarray, tiles: np.ndarray | None, values: np.ndarray | None,
                   out: np.ndarray) -> None:
        """An env step in one call (observe.agent_step): up to `skip` frames
        of the action set by `act` (0: none, for a reset's observation), then
        the observation of the first live player object left along its
        heading rotated by (cos[k], sin[k]).
        out: [frame, no player left, reward, players left, observed object]."""
        w = self._native()
        _agent_step(self._L, w, self._still, self._frame, self._done, self.frames_limit, skip, cos, sin, ux, uy,
                    d, d[:0] if tiles is None else tiles, tiles is not None,
                    _NO_VALUES if values is None else values, values is not None, out)
        self._frame = int(out[0])
        self._done = out[1] != 0.0


_NO_VALUES = np.zeros((0, 2))


__all__ = ["NativeEpisode", "NativeGame", "NativePolicy", "ensure_compiled"]
