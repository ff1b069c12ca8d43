"""The engine seam: `beyond_grid.engines.load_game` builds every game, the
protocols say what a game and an episode offer, and nothing above the engine
reaches into one engine's classes to change a game."""
from __future__ import annotations

import pickle
import re
from pathlib import Path

import pytest

from beyond_grid.engines import (
    DEFAULT_ENGINE,
    ENGINES,
    UnknownEngine,
    engine_factory,
    game_from_source,
    load_game,
)
from beyond_grid.protocol import EpisodeHandle, GameEngine
from beyond_grid.registry import UnknownGame, find_spec, load_game_spec
from beyond_grid.spec import SpecError
from dsl.runtime import PASS

ROOT = Path(__file__).resolve().parents[1]


def test_load_game_by_name_path_or_spec():
    by_name = load_game("mousecats")
    by_path = load_game(str(find_spec("MouseCats")))
    by_spec = load_game(load_game_spec("MouseCats"), engine=DEFAULT_ENGINE)
    assert {g.spec.name for g in (by_name, by_path, by_spec)} == {"MouseCats"}
    assert by_name.play("(goto cat)", 3) == by_spec.play("(goto cat)", 3)


def test_unknown_engine_and_game_are_one_line_spec_errors():
    with pytest.raises(UnknownEngine, match=r"^unknown engine 'bullet'; engines: native, pybullet$"):
        load_game("MouseCats", engine="bullet")
    with pytest.raises(UnknownEngine):
        engine_factory("bullet")
    with pytest.raises(UnknownGame, match="did you mean 'MouseCats'"):
        load_game("MouseCat")
    assert issubclass(UnknownEngine, SpecError) and DEFAULT_ENGINE in ENGINES


def test_the_reference_engine_satisfies_the_protocols():
    game = load_game("Chase")
    assert isinstance(game, GameEngine)
    ep = game.episode(game.spec.seeds[0], "(goto goal)", frames=5)
    assert isinstance(ep, EpisodeHandle) and isinstance(ep.copy(), EpisodeHandle)


def test_the_workers_factory_pickles_and_builds_the_same_game():
    spec = load_game_spec("MouseCats")
    factory = pickle.loads(pickle.dumps(engine_factory(DEFAULT_ENGINE)))
    game = factory(spec.source, spec.file)
    assert game.play("(goto cat)", 4) == game_from_source(spec.source, spec.file).play("(goto cat)", 4)


def test_an_episode_may_replace_a_templates_script_and_leaves_the_game_alone():
    game = load_game("MouseCats")
    cat = game.spec.template_names.index("Cat")
    own = game.script(cat)
    seed = game.spec.seeds[0]
    calls = []

    def stand(rt, me, binders=()):
        calls.append(me)
        return PASS

    ep = game.episode(seed, "(go (dir self))", frames=20, scripts={cat: stand})
    start = ep.state.copy()
    ep.run()
    cats = [o for o in start.objects() if int(start.tpl[o]) == cat]
    assert calls and set(calls) == set(cats)
    assert all(ep.state.x[o] == start.x[o] and ep.state.y[o] == start.y[o] for o in cats)
    assert ep.jumped == 0            # a Python script may read the frame count: no settled jump
    # the copy keeps the replacement; the game and its next episodes do not
    assert ep.copy().sim.overrides == {cat: stand}
    assert game.script(cat) is own
    plain = game.episode(seed, "(go (dir self))", frames=20)
    plain.run()
    assert any(plain.state.x[o] != start.x[o] for o in cats)


def test_trim_caches_keeps_the_newest_seeds():
    game = load_game("ButtonCheese")
    for seed in (3, 4, 5, 6):
        game.initial_state(seed)
    game.trim_caches(2)
    assert list(game._initial) == [5, 6] and list(game._levels) == [5, 6] and list(game._worlds) == [5, 6]
    assert game.play("(goto cheese)", 3) == load_game("ButtonCheese").play("(goto cheese)", 3)


def test_only_the_seam_builds_an_engines_game():
    """Programs above the engine call load_game / game_from_source, never a
    Game class; the envs do not patch a game's scripts or trim its caches."""
    built = re.compile(r"\bGame\(")
    offenders = []
    for pkg in ("beyond_grid", "beyond_grid_cli", "synth", "agent_tools", "experiments", "benchmarks"):
        for path in (ROOT / pkg).rglob("*.py"):
            rel = path.relative_to(ROOT).as_posix()
            if rel in ("beyond_grid/engines.py", "beyond_grid/engine.py"):
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                code = line.split("#", 1)[0]
                if built.search(code) and "class " not in code and '"' not in code and "`" not in code:
                    offenders.append(f"{rel}:{n}: {line.strip()}")
                if re.search(r"\.T\[[^\]]+\]\.script\s*=|\._initial\b|\._levels\b|\._worlds\b", code):
                    offenders.append(f"{rel}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_the_multi_agent_env_shares_the_game_unchanged():
    pytest.importorskip("pettingzoo")
    from beyond_grid.envs.core import get_game
    from beyond_grid.envs.multi import BeyondGridParallelEnv
    env = BeyondGridParallelEnv("Football", frames=30)
    game = get_game("Football")
    assert env.game is game
    before = [game.script(t) for t in range(len(game.spec.templates))]
    env.reset(seed=1)
    env.step({a: 0 for a in env.agents})
    assert [game.script(t) for t in range(len(game.spec.templates))] == before
