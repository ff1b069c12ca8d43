"""A game's every DSL program linked into one bytecode set, the code the
native engine runs: the game's onFrame and, per template, its onFrame, its
sensors (one block storing each in turn), its script, its turn (the
sensors then the script, one block), onUse, onCollision (`#0` the other
object) and its lets block (what `create` calls).

    gp = link_programs(game)            # beyond_grid.engine.Game
    w = native_state(game, state, lets=gp.lets)
    sc.run(gp.code, gp.consts, w, gp.entry[t, P_SCRIPT], me)

A policy for the player is compiled on its own (`dsl.bytecode.compile_bytecode`):
it has no effects, so it needs none of this set.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dsl.bytecode import ProgramSet
from dsl.env import Env
from dsl.errors import DslError
from dsl.types import Type

# columns of GamePrograms.entry (-1: the template has none); P_TURN: its
# sensors and then its script in one block (one interpreter call a turn)
P_FRAME, P_SENSORS, P_SCRIPT, P_USE, P_COLLISION, P_LETS, P_TURN = range(7)
NP = 7


class GamePrograms(NamedTuple):
    code: np.ndarray         # int32, every program
    consts: np.ndarray       # float64
    game_frame: int          # the game's onFrame, -1 none
    entry: np.ndarray        # int64 (T, NP)
    lets: np.ndarray         # int64 (T,): entry[:, P_LETS] (NativeState.lets)
    stack: int               # the most stack slots one program uses
    extra: tuple             # the entries of link_programs' `extra` programs


def _node(fn, where: str):
    node = getattr(fn, "node", None)
    if node is None:
        raise DslError(f"{where}: a Python callable, not a DSL program: the native engine cannot run it")
    return node


def link_programs(game, extra=()) -> GamePrograms:
    """Every program of `game` (beyond_grid.engine.Game), linked, and the
    `extra` ones ((node, env) pairs: programs that may create, run against
    the game's lets); DslError naming the program for one the bytecode
    cannot hold."""
    spec = game.spec
    ps = ProgramSet()
    gframe = -1
    if game.on_frame is not None:
        genv = Env(names={}, templates=spec.template_names, binders=(), effects=True, tiles=spec.tiles)
        gframe = ps.add(_node(game.on_frame, "on_frame"), genv, origin=f"{spec.file}:on_frame")
    entry = np.full((len(game.T), NP), -1, dtype=np.int64)
    for info, t in zip(game.T, spec.templates):
        origin = f"{spec.file}:templates.{t.name}"
        env = t.env()
        types = {s.slot: s.type for s in t.sensors}
        types.update({v.slot: v.type for v in t.lets})
        if info.on_frame is not None:
            entry[info.index, P_FRAME] = ps.add(_node(info.on_frame, f"{origin}.on_frame"), env,
                                                origin=f"{origin}.on_frame")
        if info.sensors:
            items = [(slot, _node(fn, f"{origin}.sensors"), types[slot]) for slot, fn in info.sensors]
            entry[info.index, P_SENSORS] = ps.stores(items, env, origin=f"{origin}.sensors")
        if info.script is not None:
            script = _node(info.script, f"{origin}.policy")
            entry[info.index, P_SCRIPT] = ps.add(script, env, expected=Type.ACTION, origin=f"{origin}.policy")
            if info.sensors:
                entry[info.index, P_TURN] = ps.stores(items, env, then=script, expected=Type.ACTION,
                                                      origin=f"{origin}.policy")
            else:
                entry[info.index, P_TURN] = entry[info.index, P_SCRIPT]
        else:
            entry[info.index, P_TURN] = entry[info.index, P_SENSORS]
        if info.on_use is not None:
            entry[info.index, P_USE] = ps.add(_node(info.on_use, f"{origin}.on_use"), env,
                                              origin=f"{origin}.on_use")
        if info.on_collision is not None:
            entry[info.index, P_COLLISION] = ps.add(_node(info.on_collision, f"{origin}.on_collision"),
                                                    t.env(binders=(Type.OBJECT,)),
                                                    origin=f"{origin}.on_collision")
        if info.lets:
            items = [(slot, _node(fn, f"{origin}.let"), types[slot]) for slot, fn in info.lets]
            entry[info.index, P_LETS] = ps.stores(items, env, ret=True, origin=f"{origin}.let")
    more = tuple(ps.add(node, env, origin=f"extra program {k}") for k, (node, env) in enumerate(extra))
    ps.finish()
    return GamePrograms(ps.code, ps.consts, gframe, entry, np.ascontiguousarray(entry[:, P_LETS]), ps.stack,
                        more)


__all__ = ["NP", "P_COLLISION", "P_FRAME", "P_LETS", "P_SCRIPT", "P_SENSORS", "P_TURN", "P_USE",
           "GamePrograms", "link_programs"]
