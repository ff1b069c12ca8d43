"""The dependency order is one way: dsl <- beyond_grid <- synth <- beyond_grid_cli.
Each package is imported (every module of it) in a fresh interpreter and
sys.modules is checked; every import statement, function-level ones too, is
checked in the source; and the engine satisfies synth's protocols."""
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ORDER = ["dsl", "beyond_grid", "synth", "beyond_grid_cli"]


def modules(pkg):
    return sorted(f"{pkg}.{p.stem}" if p.stem != "__init__" else pkg
                  for p in (ROOT / pkg).glob("*.py") if p.stem != "__main__")


@pytest.mark.parametrize("pkg", ORDER[:-1])
def test_importing_a_package_loads_nothing_above_it(pkg):
    above = ORDER[ORDER.index(pkg) + 1:]
    code = ("import importlib, json, sys\n"
            f"for m in {modules(pkg)!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted({k.split('.')[0] for k in sys.modules})))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    loaded = set(json.loads(r.stdout))
    assert not loaded & set(above), f"{pkg} loads {sorted(loaded & set(above))}"


@pytest.mark.parametrize("pkg", ORDER)
def test_no_import_statement_reaches_up(pkg):
    above = set(ORDER[ORDER.index(pkg) + 1:])
    bad = []
    for path in sorted((ROOT / pkg).glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            bad += [f"{path.name}:{node.lineno} {n}" for n in names if n.split(".")[0] in above]
    assert not bad, bad


def test_the_engine_satisfies_the_search_protocols():
    from beyond_grid.engines import game_from_source
    from beyond_grid.registry import load_game_spec
    from synth.protocol import EpisodeLike, GameLike, PlayerLike, SpecLike
    spec = load_game_spec("MouseCats")
    assert isinstance(spec, SpecLike) and isinstance(spec.player_template, PlayerLike)
    game = game_from_source(spec.source, spec.file)
    assert isinstance(game, GameLike)
    ep = game.episode(spec.seeds[0], game.compile("(goto cat)"))
    assert isinstance(ep, EpisodeLike)


def test_the_cli_runs_as_a_module_and_the_engine_package_does_not():
    r = subprocess.run([sys.executable, "-m", "beyond_grid_cli", "games"], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 0 and "MouseCats" in r.stdout.split()
    assert not (ROOT / "beyond_grid" / "__main__.py").exists()
    assert not (ROOT / "beyond_grid" / "cli.py").exists()
