"""The dependency order is one way, layer by layer:

    dsl <- beyond_grid (the engine) <- synth (the search, which imports no
    engine) <- beyond_grid_apps, agent_tools <- beyond_grid_cli
    <- experiments, benchmarks

A package may import the layers below its own, never its own layer's other
packages or a layer above. Each package is imported (every module of it and
of its subpackages) in a fresh interpreter and sys.modules is checked; every
import statement, function-level ones too, is checked in the source of every
module of every package and subpackage; and the engine satisfies synth's
protocols."""
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = [["dsl"], ["beyond_grid"], ["synth"], ["beyond_grid_apps", "agent_tools"], ["beyond_grid_cli"],
          ["experiments", "benchmarks"]]
PACKAGES = [p for layer in LAYERS for p in layer]


def layer_of(pkg: str) -> int:
    return next(k for k, layer in enumerate(LAYERS) if pkg in layer)


def forbidden(pkg: str) -> set[str]:
    """The packages `pkg` must not import: its own layer's others and every layer above."""
    k = layer_of(pkg)
    return {p for layer in LAYERS[k:] for p in layer} - {pkg}


def sources(pkg):
    return sorted((ROOT / pkg).rglob("*.py"))


def modules(pkg):
    out = []
    for path in sources(pkg):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__main__":
            continue
        if parts[-1] == "__init__":
            parts.pop()
        out.append(".".join(parts))
    return out


def test_every_package_is_in_a_layer():
    found = {p.parent.name for p in ROOT.glob("*/__init__.py")} - {"tests", "game_specs"}
    assert found == set(PACKAGES)


@pytest.mark.parametrize("pkg", [p for p in PACKAGES if p not in LAYERS[-1]])
def test_importing_a_package_loads_nothing_above_it(pkg):
    # modules whose optional extra is not installed (torch for the PPO trainer) are skipped
    code = ("import importlib, json, sys\n"
            f"for m in {modules(pkg)!r}:\n"
            "    try: importlib.import_module(m)\n"
            "    except ImportError as e:\n"
            "        if e.name is None or e.name.split('.')[0] in " + repr(PACKAGES) + ": raise\n"
            "print(json.dumps(sorted({k.split('.')[0] for k in sys.modules})))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    loaded = set(json.loads(r.stdout))
    assert not loaded & forbidden(pkg), f"{pkg} loads {sorted(loaded & forbidden(pkg))}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_no_import_statement_reaches_up(pkg):
    above = forbidden(pkg)
    bad = []
    for path in sources(pkg):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            rel = path.relative_to(ROOT)
            bad += [f"{rel}:{node.lineno} {n}" for n in names if n.split(".")[0] in above]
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
