"""The native frame loop: `Sim.step` and `Sim.play` in numba, joining the
interpreter (`vm.interpret`, every DSL program, inlined here) and the
engine kernels (`native.frame`), in the reference's order, operation for
operation.

A frame (`step`): the queue of destroys cleared; the game's onFrame; each
live object in index order (one created during the frame at a higher index
included): its template's onFrame, the stun countdown (a stunned object's
turn ends there), its sensors block and its program (the player's policy;
or its template's script, linked after the sensors as one block: one
interpreter call), the action's turn and step (`frame.act`), then
its onUse if the action uses; the flight pass (games with physics); the
contacts (where a live object's template has onCollision) and, per pair
that started touching, a's handler with #0 = b, then b's with #0 = a; held
items following; the queued destroys. `play` steps to a frame limit, ends
when no player object is left after a destroy, and jumps to the limit once
a frame left the state exactly as it found it and drew nothing (the
reference's settled jump: every later frame would be that frame again).
In an agent episode (`Loop.ext`, a Gymnasium env's) the first live player
object at a frame's start takes the env's action after its sensors, and
the other player objects run their template's script after theirs.

Everything lives in the arrays of a `native.state.NativeState` and a
`Loop` (the programs, the statics, the scratch); the loop itself
allocates nothing (the contact pairs go into the Loop's buffer).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from beyond_grid.native import cache_depends_on, free_kernel
from beyond_grid.native import frame as NF
from beyond_grid.native import programs as _programs
from beyond_grid.native import state as _nstate
from beyond_grid.native import vm as _vm
from beyond_grid.native.programs import P_COLLISION, P_FRAME, P_SCRIPT, P_SENSORS, P_TURN, P_USE
from beyond_grid.native.state import (
    C_PEND,
    FHX,
    FHY,
    M_HALF_H,
    M_HALF_W,
    M_N,
    M_SOLID,
    M_WOX,
    M_WOY,
    SC_SCORE,
)

_kernel = free_kernel()

ITPL, ISTUN = NF.ITPL, NF.ISTUN
TCOLL = NF.TCOLL


class Loop(NamedTuple):
    """What a native episode's frames read besides its state: the game's
    linked programs, the player's policy, the per-game flags, the scratch."""
    code: np.ndarray          # the game's programs (native.programs.GamePrograms)
    consts: np.ndarray
    entry: np.ndarray         # int64 (T, NP)
    game_frame: int
    pcode: np.ndarray         # the player's policy (a dsl.bytecode Program), or one HALT
    pconsts: np.ndarray
    has_policy: bool
    player: int               # the player's template (-1: none)
    physics: bool             # the game throws or drops (Game.uses_physics)
    oslots: np.ndarray        # bool (T, S): object-valued storage slots (destroys clear them)
    st: np.ndarray            # the interpreter's scratch (vm.Scratch's arrays)
    bd: np.ndarray
    lf: np.ndarray
    lk: np.ndarray
    fe: np.ndarray
    cs: np.ndarray
    pairs: np.ndarray         # int64 (CAP (CAP - 1) / 2 + 1, 2): the contacts that start in a frame
    ob: np.ndarray            # a move's obstacles and hits (frame.move_scratch)
    hits: np.ndarray
    ext: np.ndarray           # float64 (EXT,): an agent's action for one player object (EXT_ON 0: none)


# ext: [on (0/1), bnf, use (0/1), c, s, turn (0/1)]: the controlled object
# (the first live player object at a frame's start)'s action is (bnf, use, hx c - hy s,
# hx s + hy c) for its heading (hx, hy) at its turn, or (bnf, use, 0, 0)
# without turn (an env's action, envs.core.Observer.action); the other
# player objects run their template's script, as the env's policy does
EXT_ON, EXT_BNF, EXT_USE, EXT_C, EXT_S, EXT_TURN = range(6)
EXT = 6


def no_agent() -> np.ndarray:
    return np.zeros(EXT)


# the phases of a frame, in order (`step`'s state machine)
_GAME, _OBJECT, _TURN, _POLICY, _ACT, _CONTACTS, _A_SIDE, _B_SIDE, _END = range(9)


@free_kernel(inline="always")
def step(L, w):
    """One frame of `w` (its counter is the caller's); whether a destroy ran.

    Written as a state machine around one call of the interpreter, which
    is inlined there (vm.interpret): each phase either picks the next
    program to run (code, pc, me) or does the engine's part and moves on,
    so a frame's many programs share one copy of the interpreter and
    `play` (which inlines this) pays the interpreter's setup once."""
    F, I, alive, meta = w.F, w.I, w.alive, w.meta
    ft = w.ft
    grid = (w.solid, w.ring, meta[M_WOX], meta[M_WOY])
    any_solid = meta[M_SOLID] != 0.0
    half_w = meta[M_HALF_W]
    half_h = meta[M_HALF_H]
    entry = L.entry
    w.cnt[C_PEND] = 0
    phase = _GAME
    i = 0                # the object whose turn it is
    acted = False
    q = 0                # the contact pair whose handlers run
    npairs = 0
    ext = L.ext
    agent = ext[EXT_ON] != 0.0
    ctrl = NF.first_of(I, alive, int(meta[M_N]), L.player) if agent else -1
    while True:
        code = L.code
        consts = L.consts
        pc = -1
        me = -1
        while pc < 0:                       # the next program to run, or the frame's end
            if phase == _GAME:
                phase = _OBJECT
                pc = L.game_frame
            elif phase == _OBJECT:
                if i >= int(meta[M_N]):
                    phase = _CONTACTS
                elif not alive[i]:
                    i += 1
                else:
                    phase = _TURN
                    pc = entry[I[ITPL, i], P_FRAME]
                    me = i
            elif phase == _TURN:
                t = I[ITPL, i]
                k = I[ISTUN, i]
                if k > 0:                   # stunned: the turn ends here
                    I[ISTUN, i] = k - 1
                    i += 1
                    phase = _OBJECT
                elif t == L.player and L.has_policy:
                    phase = _POLICY
                    pc = entry[t, P_SENSORS]
                    me = i
                else:                       # its sensors and its script, in one block
                    phase = _ACT
                    acted = entry[t, P_SCRIPT] >= 0
                    pc = entry[t, P_TURN]
                    me = i
            elif phase == _POLICY:
                phase = _ACT
                acted = True
                if not agent:
                    code = L.pcode
                    consts = L.pconsts
                    pc = 0
                    me = i
                elif i == ctrl:                 # the agent's action
                    L.st[0] = ext[EXT_BNF]
                    L.st[1] = ext[EXT_USE]
                    if ext[EXT_TURN] != 0.0:
                        hx = F[FHX, i]
                        hy = F[FHY, i]
                        L.st[2] = hx * ext[EXT_C] - hy * ext[EXT_S]
                        L.st[3] = hx * ext[EXT_S] + hy * ext[EXT_C]
                    else:
                        L.st[2] = 0.0
                        L.st[3] = 0.0
                else:                           # its sensors ran: its template's script
                    pc = entry[I[ITPL, i], P_SCRIPT]
                    me = i
                    acted = pc >= 0
            elif phase == _ACT:             # the action the program just left in st[:4]
                t = I[ITPL, i]
                phase = _OBJECT
                me = i
                i += 1
                if acted:
                    bnf = int(L.st[0])
                    use = L.st[1] != 0.0
                    NF.act(F, I, alive, int(meta[M_N]), ft, grid, any_solid, half_w, half_h, me, bnf,
                           L.st[2], L.st[3], L.ob, L.hits)
                    if use:
                        pc = entry[t, P_USE]
            elif phase == _CONTACTS:
                n = int(meta[M_N])
                if L.physics:
                    NF.physics(F, I, alive, n, ft, half_w, half_h)
                colliders = False
                for o in range(n):
                    if alive[o] and ft[I[ITPL, o], TCOLL] != 0.0:
                        colliders = True
                        break
                npairs = NF.contacts_into(F, I, alive, w.contact, n, ft, L.pairs) if colliders else 0
                q = 0
                phase = _A_SIDE
            elif phase == _A_SIDE:          # pair q: a's handler with #0 = b
                if q >= npairs:
                    phase = _END
                else:
                    phase = _B_SIDE
                    me = L.pairs[q, 0]
                    pc = entry[I[ITPL, me], P_COLLISION]
                    if pc >= 0:
                        L.bd[0] = L.pairs[q, 1]
            elif phase == _B_SIDE:          # then b's with #0 = a
                phase = _A_SIDE
                me = L.pairs[q, 1]
                pc = entry[I[ITPL, me], P_COLLISION]
                if pc >= 0:
                    L.bd[0] = L.pairs[q, 0]
                q += 1
            else:                           # _END: held items follow, the queued destroys
                n = int(meta[M_N])
                NF.follow(F, I, alive, n, ft)
                k = w.cnt[C_PEND]
                if k > 0:
                    n = NF.destroys(I, alive, w.contact, n, w.pend[:k], w.sto, L.oslots)
                    meta[M_N] = n
                    w.cnt[C_PEND] = 0
                    return True
                return False
        _vm.interpret(code, consts, w, pc, me, L.st, L.bd, L.lf, L.lk, L.fe, L.cs)


class Still(NamedTuple):
    """The state after the frame before, for the settled jump: the cheap
    part every frame, the rest once the cheap part stood still."""
    F: np.ndarray
    I: np.ndarray
    alive: np.ndarray
    sto: np.ndarray
    contact: np.ndarray
    surf: np.ndarray
    sc: np.ndarray            # [score, n, full part taken (0/1), cheap part taken (0/1)]


def still_for(w) -> Still:
    return Still(np.empty_like(w.F), np.empty_like(w.I), np.empty_like(w.alive), np.empty_like(w.sto),
                 np.empty_like(w.contact), np.empty_like(w.surf), np.zeros(4))


@_kernel
def _same_cheap(w, s):
    n = int(w.meta[M_N])
    if s.sc[3] == 0.0 or n != int(s.sc[1]):
        return False
    if w.sc.view(np.int64)[SC_SCORE] != s.sc.view(np.int64)[0]:
        return False
    Fv = w.F.view(np.int64)
    Sv = s.F.view(np.int64)
    for r in range(w.F.shape[0]):
        for o in range(n):
            if Fv[r, o] != Sv[r, o]:
                return False
    for r in range(w.I.shape[0]):
        for o in range(n):
            if w.I[r, o] != s.I[r, o]:
                return False
    for o in range(n):  # noqa: SIM110 (numba compiles no generator)
        if w.alive[o] != s.alive[o]:
            return False
    return True


@_kernel
def _same_rest(w, s):
    n = int(w.meta[M_N])
    a = w.sto.view(np.int64)
    b = s.sto.view(np.int64)
    for o in range(n):
        for k in range(w.sto.shape[1]):
            if a[o, k, 0] != b[o, k, 0] or a[o, k, 1] != b[o, k, 1]:
                return False
    for i in range(n):
        for j in range(n):
            if w.contact[i, j] != s.contact[i, j]:
                return False
    for i in range(w.surf.shape[0]):
        for j in range(w.surf.shape[1]):
            if w.surf[i, j] != s.surf[i, j]:
                return False
    return True


@_kernel
def _take_cheap(w, s):
    n = int(w.meta[M_N])
    for r in range(w.F.shape[0]):
        for o in range(n):
            s.F[r, o] = w.F[r, o]
    for r in range(w.I.shape[0]):
        for o in range(n):
            s.I[r, o] = w.I[r, o]
    for o in range(n):
        s.alive[o] = w.alive[o]
    s.sc[0] = w.sc[SC_SCORE]
    s.sc[1] = n
    s.sc[3] = 1.0


@_kernel
def _take_rest(w, s):
    for o in range(w.sto.shape[0]):
        for k in range(w.sto.shape[1]):
            s.sto[o, k, 0] = w.sto[o, k, 0]
            s.sto[o, k, 1] = w.sto[o, k, 1]
    for i in range(w.contact.shape[0]):
        for j in range(w.contact.shape[1]):
            s.contact[i, j] = w.contact[i, j]
    for i in range(w.surf.shape[0]):
        for j in range(w.surf.shape[1]):
            s.surf[i, j] = w.surf[i, j]
    s.sc[2] = 1.0


@_kernel
def settled(w, s, drew):
    """Whether the frame just played left the state as the one before left
    it and drew nothing (then every later frame is that frame again)."""
    if drew:
        s.sc[2] = 0.0
        _take_cheap(w, s)
        return False
    if not _same_cheap(w, s):
        s.sc[2] = 0.0
        _take_cheap(w, s)
        return False
    if s.sc[2] != 0.0 and _same_rest(w, s):
        return True
    _take_rest(w, s)
    return False


@_kernel
def play(L, w, s, frame, limit, jump):
    """Frames from `frame` to `limit`: (frame reached, no player left,
    frames jumped). `s` is only this call's (it starts empty), so episodes
    may share one (NativeGame.still)."""
    s.sc[2] = 0.0
    s.sc[3] = 0.0
    while frame < limit:
        g0 = w.rng[0]
        g1 = w.rng[1]
        frame += 1
        if step(L, w) and NF.player_count(w.I, w.alive, int(w.meta[M_N]), L.player) == 0:
            return frame, True, 0
        if jump and frame < limit and settled(w, s, w.rng[0] != g0 or w.rng[1] != g1):
            return limit, False, limit - frame
    return frame, False, 0


# the loop inlines the VM, the frame kernels and the state's layout: an edit to any compiles it again
cache_depends_on(globals(), NF, _vm, _nstate, _programs)
