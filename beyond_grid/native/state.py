"""The native state: one layout for the native kernels (the interpreter,
`vm`, runs on it; its geometry fields are `geometry`'s tables), built from
the Python engine's `State` by `native_state`.

`NativeState` is a NamedTuple of arrays (numba takes it as a struct; no
Python object reaches a kernel). Between frames its F, I, alive and surf are
the `State`'s own buffers (no copy: a kernel writing them writes the
State); the rest is built (storage encoded) or static per level (cached).

    field  dtype   shape          contents
    F      float64 (9, CAP)       State._f: x, y, z, heading x, y, velocity x,
                                  y, z, hp (rows FX FY FHX FHY are read)
    I      int64   (4, CAP)       State._i: template, stun, holder, equipped
                                  (-1: none; rows ITPL IHOLD IEQ are read)
    alive  bool    (CAP,)         State.alive
    sto    float64 (CAP, S, 2)    storage: every sensor and let of an object by
                                  slot, as bytecode values (`encode`: bools 0/1,
                                  objects and templates as ints, -1 none; a
                                  vector in both columns; a tile its code point;
                                  no action-typed slots: `native_state` raises)
    tt     float64 (T, 6)         per template, columns TR TBOX THX THY TSPEED
                                  TBLOCK (radius, is a box, half sizes, speed,
                                  blocks vision)
    meta   float64 (META,)        M_W M_H: arena size; M_GOX M_GOY: the surface
                                  grid's origin (engine.tile_index's offsets);
                                  M_BLOCKER: any template blocks vision;
                                  M_SOLID: the level has solid tiles; M_N:
                                  State.n (objects 0..n-1 exist or existed);
                                  M_HALF_W M_HALF_H: half the arena; M_WOX M_WOY:
                                  the solid grid's origin (World's W/2, H/2)
    surf   uint32  (H, W)         surface tile code points (State.surface's buffer)
    solid  bool    (GH, GW)       solid tiles (World.solid; (1, 1) False if none)
    ring   int64   (GH, GW)       World's ring distance (geometry.clearance's table)
    redge  float64 (E, 7)         the exact ray rule's edges (`world.edge_table`)
    rstart int64   (C,)           per padded tile, its edges' start in rlist (CSR)
    rlist  int64   (L,)           edge indices, local to one radius's rows
    rgeo   int64   (T, RG)        per template (by its radius): rows of the three
                                  above, R_E0:R_E1, R_S0:R_S1, R_L0:R_L1, and the
                                  padded grid's R_P, R_NX, R_NY

    rng    uint64  (2,)           the generator (`beyond_grid.native.rng`; a copy
                                  of State.rng's: `store` writes it back)
    sc     float64 (SC,)          SC_SCORE: the score (State.score)
    cnt    int64   (CNT,)         C_PEND: how many destroys are queued in pend
    pend   int64   (CAP,)         the queued destroys (State.pending), in order, each once
    contact bool   (CAP, CAP)     State.contact's buffer
    ft     float64 (T, NCOL)      `frame.frame_table` (what create and position read)
    lsolid bool    (H, W)         the level's solid tiles (create's random tile)
    dflt   float64 (T, S, 2)      each template's storage before its lets (encoded)
    lets   int64   (T,)           each template's lets block in the linked code
                                  (`dsl.bytecode.ProgramSet.stores`), -1 none,
                                  LETS_UNKNOWN when no game program set is linked
    tbuf   bool    (2, H * W)     create's scratch (frame.create_into)

The geometry fields are `beyond_grid.native.geometry`'s tables: `grid(w)` is its
(solid, ring, ox, oy) and `rays(w, t)` its per-radius tuple for template t
(`geometry.radius_tables`), the arguments of geometry.sweep / move / inside.
Templates of one radius share rows.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from beyond_grid import state as _state
from beyond_grid.native import cache_depends_on, free_kernel, geometry
from beyond_grid.native import frame as NF
from beyond_grid.native import rng as R

# the rows of F and I the kernels read: State._f's and State._i's order (checked)
FX, FY, FHX, FHY = 0, 1, 3, 4
ITPL, IHOLD, IEQ = 0, 2, 3
assert [_state._FLOATS[k] for k in (FX, FY, FHX, FHY)] == ["x", "y", "hx", "hy"]
assert [_state._INTS[k] for k in (ITPL, IHOLD, IEQ)] == ["tpl", "holder", "equipped"]

# columns of tt
TR, TBOX, THX, THY, TSPEED, TBLOCK = range(6)
TT = 6

# fields of meta
M_W, M_H, M_GOX, M_GOY, M_BLOCKER, M_SOLID, M_N, M_HALF_W, M_HALF_H, M_WOX, M_WOY = range(11)
META = 11

# fields of sc and cnt; lets' "not linked"
SC_SCORE = 0
SC = 1
C_PEND = 0
CNT = 1
LETS_UNKNOWN = -2

# columns of rgeo
R_E0, R_E1, R_S0, R_S1, R_L0, R_L1, R_P, R_NX, R_NY = range(9)
RG = 9


class NativeState(NamedTuple):
    F: np.ndarray
    I: np.ndarray
    alive: np.ndarray
    sto: np.ndarray
    tt: np.ndarray
    meta: np.ndarray
    surf: np.ndarray
    solid: np.ndarray
    ring: np.ndarray
    redge: np.ndarray
    rstart: np.ndarray
    rlist: np.ndarray
    rgeo: np.ndarray
    rng: np.ndarray
    sc: np.ndarray
    cnt: np.ndarray
    pend: np.ndarray
    contact: np.ndarray
    ft: np.ndarray
    lsolid: np.ndarray
    dflt: np.ndarray
    lets: np.ndarray
    tbuf: np.ndarray


# --- geometry's arguments from a NativeState (inlined: building a tuple of views costs nothing) ---

@free_kernel(inline="always")
def grid(w):
    """geometry's grid: (solid, ring, ox, oy)."""
    return w.solid, w.ring, w.meta[M_WOX], w.meta[M_WOY]


@free_kernel(inline="always")
def rays(w, t):
    """geometry's ray tables for template t's radius (geometry.radius_tables)."""
    g = w.rgeo
    return (w.redge[g[t, R_E0]:g[t, R_E1]], w.rstart[g[t, R_S0]:g[t, R_S1]], w.rlist[g[t, R_L0]:g[t, R_L1]],
            float(g[t, R_P]), g[t, R_NX], g[t, R_NY])


# --- building ----------------------------------------------------------------------------------

def template_table(game) -> np.ndarray:
    """tt for `game` (beyond_grid.engine.Game)."""
    tt = np.zeros((len(game.T), TT))
    for k, t in enumerate(game.T):
        tt[k] = (t.r, float(t.box), t.hx, t.hy, t.speed, float(t.blocks))
    return tt


def encode(value, t) -> tuple[float, float]:
    """A storage value of DSL type t as its two slots (dsl.bytecode's layout)."""
    if value is None:
        return 0.0, 0.0
    name = getattr(t, "value", str(t))
    if name == "vector":
        return float(value[0]), float(value[1])
    if name == "tile":
        return (float(ord(value)) if value else 0.0), 0.0
    return float(value), 0.0


_STATIC: dict = {}       # (id(world), radii) -> (world, tables): static per level


def static_tables(game, world) -> tuple[np.ndarray, ...]:
    """(solid, ring, redge, rstart, rlist, rgeo) for `world` (a level's
    beyond_grid.world.World, or None) and game's template radii; cached."""
    radii = tuple(float(t.r) for t in game.T)
    key = (id(world), radii)
    got = _STATIC.get(key)
    if got is not None and got[0] is world:
        return got[1]
    rgeo = np.zeros((len(radii), RG), dtype=np.int64)
    if world is None or not world.any_solid:
        solid = np.zeros((1, 1), dtype=np.bool_)
        ring = np.zeros((1, 1), dtype=np.int64)
        redge = np.zeros((0, 7))
        rstart = np.zeros(1, dtype=np.int64)
        rlist = np.zeros(0, dtype=np.int64)
        rgeo[:, R_S1] = 1
        rgeo[:, R_NX] = rgeo[:, R_NY] = 1
    else:
        # a writable copy: World's grid is read-only, and numba types a read-only
        # array apart (every kernel would be compiled a second time for solid levels)
        solid = np.array(world.solid, dtype=np.bool_, order="C")
        ring = geometry.ring_table(solid)
        edges, starts, lists = [], [], []
        ne = ns = nl = 0
        rows: dict[float, np.ndarray] = {}
        for k, r in enumerate(radii):
            row = rows.get(r)
            if row is None:
                e, s, li, P, NX, NY = geometry.radius_tables(solid, r)
                row = rows[r] = np.array((ne, ne + len(e), ns, ns + len(s), nl, nl + len(li), int(P), NX, NY))
                edges.append(e)
                starts.append(s)
                lists.append(li)
                ne, ns, nl = ne + len(e), ns + len(s), nl + len(li)
            rgeo[k] = row
        redge = np.ascontiguousarray(np.concatenate(edges).reshape(-1, 7))
        rstart = np.ascontiguousarray(np.concatenate(starts), dtype=np.int64)
        rlist = np.ascontiguousarray(np.concatenate(lists), dtype=np.int64)
    tables = (solid, ring, redge, rstart, rlist, rgeo)
    if len(_STATIC) > 64:
        _STATIC.clear()
    _STATIC[key] = (world, tables)
    return tables


def storage_types(game) -> tuple[list[dict], int]:
    """Per template, its storage slots' DSL types; the most slots any has.
    ValueError for an action-typed slot (the layout holds two columns)."""
    types = []
    nslots = 1
    for t in game.spec.templates:
        ty: dict[int, object] = {s.slot: s.type for s in t.sensors}
        ty.update({v.slot: v.type for v in t.lets})
        for slot, typ in ty.items():
            if getattr(typ, "value", str(typ)) == "action":      # 4 wide: sto holds 2
                raise ValueError(f"{t.name}: storage slot {slot} is action-typed (not in the native layout)")
        types.append(ty)
        nslots = max(nslots, max(ty, default=-1) + 1)
    return types, nslots


def encode_storage(game, state) -> np.ndarray:
    """State.storage as sto (CAP, S, 2)."""
    types, nslots = storage_types(game)
    sto = np.zeros((state.capacity, nslots, 2))
    for o in range(state.n):
        vals = state.storage[o]
        if not state.alive[o] or vals is None:
            continue
        ty = types[int(state.tpl[o])]
        for slot, v in enumerate(vals):
            sto[o, slot] = encode(v, ty.get(slot))
    return sto


def decode_storage(game, state, sto: np.ndarray) -> None:
    """sto written back into State.storage (the inverse of encode_storage
    for every live object; a dead slot's storage is None)."""
    types, _ = storage_types(game)
    for o in range(state.n):
        if not state.alive[o]:
            state.storage[o] = None
            continue
        t = int(state.tpl[o])
        vals: list = []
        for slot in range(len(game.T[t].defaults)):
            typ = types[t].get(slot)
            vals.append(None if typ is None else
                        decode_value(getattr(typ, "value", str(typ)), float(sto[o, slot, 0]), float(sto[o, slot, 1])))
        state.storage[o] = vals


def decode_value(name: str, a: float, b: float):
    """A storage value of the DSL type named `name` from its two slots (the
    inverse of `encode`)."""
    if name == "vector":
        return (a, b)
    if name == "bool":
        return a != 0.0
    if name in ("object", "template"):
        return int(a)
    if name == "tile":
        return chr(int(a)) if a else ""
    return a


_DFLT: dict = {}


def defaults_table(game, nslots: int) -> np.ndarray:
    """dflt: each template's storage before its lets (TemplateInfo.defaults), encoded."""
    key = (id(game), nslots)
    got = _DFLT.get(key)
    if got is not None and got[0] is game:
        return got[1]
    types, _ = storage_types(game)
    d = np.zeros((len(game.T), nslots, 2))
    for t in game.T:
        for slot, v in enumerate(t.defaults):
            d[t.index, slot] = encode(v, types[t.index].get(slot))
    _DFLT[key] = (game, d)
    return d


def native_state(game, state, tt: np.ndarray | None = None, lets: np.ndarray | None = None) -> NativeState:
    """The native view of `state` (between frames: its arrays complete) of
    the Python engine's `game` (beyond_grid.engine.Game); tt: its
    `template_table`, when the caller keeps one; lets: the lets blocks'
    entries of the game's linked programs (`beyond_grid.native.programs`).
    The generator, the score and the queued destroys are copies (`store`
    writes them back), the storage encoded (`decode_storage`)."""
    sto = encode_storage(game, state)
    world = state.world
    solid, ring, redge, rstart, rlist, rgeo = static_tables(game, world)
    meta = np.zeros(META)
    meta[M_W] = game.width
    meta[M_H] = game.height
    meta[M_GOX] = game.grid_ox
    meta[M_GOY] = game.grid_oy
    meta[M_BLOCKER] = float(game.any_blocker)
    meta[M_SOLID] = float(world is not None and world.any_solid)
    meta[M_N] = state.n
    meta[M_HALF_W] = 0.5 * game.width
    meta[M_HALF_H] = 0.5 * game.height
    meta[M_WOX] = solid.shape[1] / 2.0
    meta[M_WOY] = solid.shape[0] / 2.0
    surf = np.ascontiguousarray(state.surface).view(np.uint32)
    cap = state.capacity
    pend = np.zeros(cap, dtype=np.int64)        # each object queued once (vm._queue)
    queued = list(dict.fromkeys(state.pending))
    pend[:len(queued)] = queued
    cnt = np.zeros(CNT, dtype=np.int64)
    cnt[C_PEND] = len(queued)
    sc = np.zeros(SC)
    sc[SC_SCORE] = state.score
    lsolid = np.array(world.solid if world is not None else np.zeros((1, 1)), dtype=np.bool_, order="C")
    if lets is None:
        lets = np.full(len(game.T), LETS_UNKNOWN, dtype=np.int64)
    return NativeState(state._f, state._i, state.alive, sto, template_table(game) if tt is None else tt, meta,
                       surf, solid, ring, redge, rstart, rlist, rgeo, R.from_pcg(state.rng), sc, cnt, pend,
                       state.contact, NF.frame_table(game), lsolid, defaults_table(game, sto.shape[1]),
                       np.ascontiguousarray(lets, dtype=np.int64), np.zeros((2, lsolid.size), dtype=np.bool_))


# what frames write and a later frame reads (the rest are the game's and the
# level's tables, shared; and tbuf, create's scratch, shared too: filled
# afresh at every use, by one frame at a time)
MUTABLE = ("F", "I", "alive", "sto", "meta", "surf", "rng", "sc", "cnt", "pend", "contact")


def copy_state(w: NativeState) -> NativeState:
    """A copy of `w` to play on: its own arrays of everything a frame
    writes (MUTABLE), the static tables shared."""
    return w._replace(**{k: getattr(w, k).copy() for k in MUTABLE})


def store_into(game, state, w: NativeState) -> None:
    """`store`, for a native state with arrays of its own (copy_state):
    its F, I, alive, contact and surface copied into the state's too."""
    state._f[...] = w.F
    state._i[...] = w.I
    state.alive[...] = w.alive
    state.contact[...] = w.contact
    state.surface[...] = w.surf.view(state.surface.dtype).reshape(state.surface.shape)
    store(game, state, w)


def store(game, state, w: NativeState) -> None:
    """What the native kernels changed, written back into `state`: storage,
    the generator, the score, the queued destroys, n (the arrays F, I,
    alive, surface and contact are the state's own)."""
    state.n = int(w.meta[M_N])
    decode_storage(game, state, w.sto)
    state.rng = R.to_pcg(w.rng)
    state.score = float(w.sc[SC_SCORE])
    state.pending[:] = [int(o) for o in w.pend[:int(w.cnt[C_PEND])]]


# the kernels read geometry's tables' layout: an edit there compiles them again
cache_depends_on(globals(), geometry)
