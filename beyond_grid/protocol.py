"""What a game engine offers the programs above it (the command line, the
agent tool, the envs, the replay, the experiments): typed protocols, so that
they depend on these methods and not on one engine's classes or privates.
`beyond_grid.engines.load_game` builds one; `beyond_grid.engine.Game` and its
`Episode` (the pybullet reference engine) satisfy them
(tests/test_engines.py checks it). The search's narrower view of the same
objects is `synth.protocol`.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any, Protocol, runtime_checkable

from beyond_grid.spec import GameSpec


@runtime_checkable
class EpisodeHandle(Protocol):
    """One rollout from a seed's initial state."""
    frames_limit: int          # the episode ends at this frame at the latest
    jumped: int                # frames run() skipped once the world had settled

    @property
    def state(self) -> Any: ...        # the live state (copy it to branch)

    @property
    def score(self) -> float: ...

    @property
    def frame(self) -> int: ...

    @property
    def done(self) -> bool: ...

    def step(self) -> float: ...       # one frame; its reward

    def run(self, stop: Any = None, jump: bool = True) -> float: ...   # to the end; the score

    def copy(self) -> EpisodeHandle: ...


@runtime_checkable
class GameEngine(Protocol):
    """A game spec compiled once by an engine; levels and states per seed."""
    spec: GameSpec
    width: float
    height: float
    player_index: int          # the player template's index (-1: none)

    def compile(self, program: Any, origin: str = "policy") -> Any: ...   # a policy

    def episode(self, seed: int, policy: Any = None, trace: Callable | None = None,
                frames: int | None = None, state: Any = None,
                scripts: Mapping[int, Callable] | None = None) -> EpisodeHandle: ...

    def play(self, policy: Any = None, seed: int | None = None, trace: Callable | None = None) -> float: ...

    def evaluate(self, policy: Any = None, seeds: Iterable[int] | None = None) -> dict: ...

    def initial_state(self, seed: int) -> Any: ...

    def level(self, seed: int) -> Any: ...

    def script(self, template: int) -> Callable | None: ...   # a template's own compiled script

    def memo(self, max_mb: float = 2048.0, frames: int | None = None) -> Any: ...   # or None

    def trim_caches(self, keep: int) -> None: ...   # bound the per-seed caches

    def close(self) -> None: ...


__all__ = ["EpisodeHandle", "GameEngine"]
