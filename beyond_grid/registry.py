"""Finding games: the YAML files of `game_specs/`, or any spec file by path."""
from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

from beyond_grid.spec import GameSpec, SpecError, load_spec


class UnknownGame(SpecError):
    """No game by that name."""


def _spec_dir() -> Path:
    return Path(str(resources.files("game_specs")))


def game_files() -> dict[str, Path]:
    """Game name (as in its spec) -> file, in alphabetical order."""
    out = {}
    for path in sorted(_spec_dir().glob("*.yaml")):
        out[_name_of(path)] = path
    return dict(sorted(out.items(), key=lambda kv: kv[0].lower()))


def _name_of(path: Path) -> str:
    # the name line is cheap to read without validating the whole file
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("name:"):
            return line.split(":", 1)[1].strip().strip("'\"")
    return path.stem


def game_names() -> list[str]:
    return list(game_files())


def find_spec(name: str) -> Path:
    """The spec file of game `name` (case-insensitive), or a path to a YAML file."""
    if name.endswith((".yaml", ".yml")) or "/" in name:
        path = Path(name)
        if not path.is_file():
            raise UnknownGame(f"{name}: no such spec file")
        return path
    files = game_files()
    for n, path in files.items():
        if n.lower() == name.lower() or path.stem == name.lower():
            return path
    close = difflib.get_close_matches(name, list(files), n=1, cutoff=0.5)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise UnknownGame(f"unknown game '{name}'{hint}; games: {', '.join(files)}")


def load_game_spec(name: str) -> GameSpec:
    return load_spec(find_spec(name))
