"""What a Gymnasium env observes, over a native state (beyond_grid.envs.core's
Observer, the native engine's side): the player disc's sweeps in the
observation's directions, the tile probes and the sensors' values
(`observe`); and an env step's frames with that observation after them,
in one call (`agent_step`)."""
from __future__ import annotations

import sys

from beyond_grid.native import cache_depends_on, cached, free_kernel
from beyond_grid.native import frame as NF
from beyond_grid.native import loop as _loop
from beyond_grid.native import vm as _vm
from beyond_grid.native.programs import P_SENSORS
from beyond_grid.native.state import FHX, FHY, FX, FY, ITPL, M_N, SC_SCORE


@free_kernel()
def rays_and_tiles(w, me, ux, uy, d, tiles, want_tiles):
    """d[k]: `me`'s sweep along (ux[k], uy[k]) (Runtime.sweep, no target);
    tiles[k] (want_tiles): 1.0 where the surface tile at its centre plus
    (ux[k], uy[k]) is E (the DSL's `tile`), else 0.0."""
    for k in range(ux.shape[0]):
        d[k] = _vm.sweep(w, me, ux[k], uy[k])
    if want_tiles:
        px = w.F[FX, me]
        py = w.F[FY, me]
        for k in range(ux.shape[0]):
            tiles[k] = _vm.tile_is_e(w, px + ux[k], py + uy[k])


@free_kernel()
def observe(L, w, me, ux, uy, d, tiles, want_tiles, values, want_values):
    """rays_and_tiles; and values (want_values): me's storage row after its
    template's sensors block ran (Observer._sensors), the row then put back."""
    rays_and_tiles(w, me, ux, uy, d, tiles, want_tiles)
    if want_values:
        S = w.sto.shape[1]
        for k in range(S):
            values[S + k, 0] = w.sto[me, k, 0]     # the row as it was, kept below the values
            values[S + k, 1] = w.sto[me, k, 1]
        pc = L.entry[w.I[ITPL, me], P_SENSORS]
        if pc >= 0:
            _vm.run(L.code, L.consts, w, pc, me, L.st, L.bd, L.lf, L.lk, L.fe, L.cs)
        for k in range(S):
            values[k, 0] = w.sto[me, k, 0]
            values[k, 1] = w.sto[me, k, 1]
            w.sto[me, k, 0] = values[S + k, 0]
            w.sto[me, k, 1] = values[S + k, 1]


@free_kernel()
def agent_step(L, w, still, frame, gone, limit, skip, cos, sin, ux, uy, d, tiles, want_tiles, values, want_values,
               out):
    """An env step (envs.core.BeyondGridEnv.step on a native agent episode):
    up to `skip` frames from `frame` (to `limit`; none once no player is
    left: `gone`), then the observation of the first live player object left, if
    any (`observe`, along its heading rotated by (cos[k], sin[k])).
    out: [frame, no player left (0/1), the frames' rewards (summed frame
    by frame, as the env sums them), players left, the observed object]."""
    reward = 0.0
    k = 0
    while k < skip and not gone and frame < limit:
        before = w.sc[SC_SCORE]
        frame, gone, _ = _loop.play(L, w, still, frame, frame + 1, False)
        reward += w.sc[SC_SCORE] - before
        k += 1
    n = int(w.meta[M_N])
    players = NF.player_count(w.I, w.alive, n, L.player)
    me = NF.first_of(w.I, w.alive, n, L.player)
    out[0] = frame
    out[1] = 1.0 if gone else 0.0
    out[2] = reward
    out[3] = players
    out[4] = me
    if me >= 0:
        hx = w.F[FHX, me]
        hy = w.F[FHY, me]
        for j in range(cos.shape[0]):
            ux[j] = hx * cos[j] - hy * sin[j]
            uy[j] = hx * sin[j] + hy * cos[j]
        observe(L, w, me, ux, uy, d, tiles, want_tiles, values, want_values)


def announce_compile() -> None:
    """Say on stderr, once, when the env's kernels must be compiled (the
    first env step on a machine compiles them, in about a minute)."""
    if not _ANNOUNCED[0] and not cached(agent_step):
        print("compiling the native env's step, once: about a minute", file=sys.stderr, flush=True)
    _ANNOUNCED[0] = True


_ANNOUNCED = [False]


# the kernels inline the VM's rays, the loop and the state's layout: an edit to any compiles them again
cache_depends_on(globals(), _vm, _loop, NF)
