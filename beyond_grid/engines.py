"""The engine seam: every program that plays a game builds it here.

    load_game("MouseCats")                       -> a game (beyond_grid.protocol.GameEngine)
    load_game("my_game.yaml", engine="pybullet")
    load_game(spec)                              # an already loaded GameSpec
    game_from_source(spec_source, spec_file)     # the search workers' factory
    engine_factory(engine)                       # that factory bound to an engine (picklable, for Ray)

`ENGINES` names the engines there are. `native`, the default, plays its
frames in numba (`beyond_grid.native.game.NativeGame`: every DSL program as
bytecode, the frame loop compiled; compiled once per machine). `pybullet`
is the readable reference: Python over numpy, static geometry and rays in
pybullet's `rayTestBatch` (`beyond_grid.engine.Game`). Both give the same
scores, frame counts and states, bit for bit (tests/test_native_engine.py).
Callers name an engine, never a class.
"""
from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

from beyond_grid.protocol import GameEngine
from beyond_grid.registry import load_game_spec
from beyond_grid.spec import GameSpec, SpecError, parse_spec

ENGINES: tuple[str, ...] = ("native", "pybullet")
DEFAULT_ENGINE = "native"


class UnknownEngine(SpecError):
    """No engine by that name."""


def check_engine(engine: str) -> str:
    """`engine` if it names an engine; else UnknownEngine (one line, naming them)."""
    if engine not in ENGINES:
        raise UnknownEngine(f"unknown engine '{engine}'; engines: {', '.join(ENGINES)}")
    return engine


def _build(spec: GameSpec, engine: str) -> GameEngine:
    check_engine(engine)
    if engine == "native":
        from beyond_grid.native.game import NativeGame
        return NativeGame(spec)
    from beyond_grid.engine import Game
    return Game(spec)


def load_game(game: str | Path | GameSpec, engine: str = DEFAULT_ENGINE) -> GameEngine:
    """The game named `game` (any case; or a spec file's path; or a loaded
    spec), built by `engine`. UnknownGame / UnknownEngine / SpecError: one line."""
    check_engine(engine)
    spec = game if isinstance(game, GameSpec) else load_game_spec(str(game))
    return _build(spec, engine)


def game_from_source(spec_source: str, spec_file: str, engine: str = DEFAULT_ENGINE) -> GameEngine:
    """The game for a spec's YAML text (`synth.protocol.GameFactory`): each
    search worker calls it after the fork, so every process builds its own."""
    return _build(parse_spec(spec_source, spec_file), engine)


def engine_factory(engine: str = DEFAULT_ENGINE) -> Callable[[str, str], GameEngine]:
    """`game_from_source` bound to `engine`: a module-level function wrapped
    in functools.partial, so it pickles by name (Ray, forked pools)."""
    check_engine(engine)
    if engine == DEFAULT_ENGINE:
        return game_from_source
    return functools.partial(game_from_source, engine=engine)


__all__ = ["DEFAULT_ENGINE", "ENGINES", "UnknownEngine", "check_engine", "engine_factory",
           "game_from_source", "load_game"]
