"""What the search needs of a game, as typed protocols: synth imports no
engine. The caller (the CLI, a test) hands the search a spec object with
these fields and a `GameFactory` that builds, inside each worker, a game with
these methods; the engine's `beyond_grid.spec.GameSpec` and
`beyond_grid.engine.Game` satisfy them (tests/test_layering.py checks it).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class SensorLike(Protocol):
    name: str
    type: Any              # a dsl.types.Type


@runtime_checkable
class PlayerLike(Protocol):
    """The player's template: what the search grammar is built from."""
    functions: Sequence[str]          # grammar rows added to the search
    sensors: Sequence[Any]            # SensorLike: name and type
    patterns: Sequence[Any]           # the game's antipatterns (dsl Nodes)

    @property
    def required(self) -> Sequence[str]: ...   # sensors every candidate must read


@runtime_checkable
class SpecLike(Protocol):
    """A game description, as far as the search reads it."""
    name: str
    file: str
    source: str                       # the text the workers rebuild the game from
    seeds: Sequence[int]              # the evaluation seeds
    player: str
    search: Mapping[str, Any] | None  # {"min_length", "max_length", ...}
    policies: Mapping[str, Any] | None    # "original": the baseline's text

    @property
    def player_template(self) -> Any: ...     # PlayerLike

    @property
    def has_use(self) -> bool: ...

    @property
    def template_names(self) -> Sequence[str]: ...

    def heldout_seeds(self, n: int) -> Sequence[int]: ...

    def first_seeds(self, n: int | None = None) -> Sequence[int]: ...   # ValueError when out of range


@runtime_checkable
class EpisodeLike(Protocol):
    @property
    def frame(self) -> int: ...         # frames played (jumped ones included)

    @property
    def jumped(self) -> int: ...        # frames run() skipped, not simulated (the settled jump)

    def run(self) -> float: ...


@runtime_checkable
class MemoResult(Protocol):
    score: float
    frames: int            # frames the rollout covered
    simulated: int         # ... of which simulated
    checked: int           # ... of which checked against a recorded trajectory
    hit: bool              # no frame simulated


@runtime_checkable
class MemoLike(Protocol):
    """A game's behavioural memo: the same score, bit for bit, as a rollout."""

    def run(self, seed: int, policy: Any) -> MemoResult: ...


@runtime_checkable
class GameLike(Protocol):
    """A game built in a worker: programs compiled once, rolled out per seed."""

    def compile(self, text: str) -> Any: ...

    def episode(self, seed: int, policy: Any) -> EpisodeLike: ...

    def memo(self, max_mb: float) -> MemoLike | None: ...   # None: this game keeps no memo

    def close(self) -> None: ...


class GameFactory(Protocol):
    """Builds a worker's game from the spec text (after any fork); for Ray it
    must be importable by name (a module-level function)."""

    def __call__(self, spec_source: str, spec_file: str) -> GameLike: ...


__all__ = ["EpisodeLike", "GameFactory", "GameLike", "MemoLike", "MemoResult", "PlayerLike", "SensorLike", "SpecLike"]
