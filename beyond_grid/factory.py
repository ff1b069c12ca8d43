"""The engine as the search takes it: a game factory (`synth.protocol.GameFactory`).

    game_from_source(spec_source, spec_file) -> beyond_grid.engine.Game

Each search worker calls it after the fork, so every process builds its own
physics; importable by name, as Ray needs.
"""
from __future__ import annotations


def game_from_source(spec_source: str, spec_file: str):
    """The engine's Game for a spec's YAML text."""
    from beyond_grid.engine import Game
    from beyond_grid.spec import parse_spec
    return Game(parse_spec(spec_source, spec_file))


__all__ = ["game_from_source"]
