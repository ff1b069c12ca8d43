"""Every expression of the original's 14 game files parses, type-checks in
the Env the engine gives it, and compiles (tests/original_exprs.py)."""
import pytest

from dsl import DslError, Env, Type, check, compile_expr, parse
from tests.original_exprs import GAMES


def _template_envs(game: dict, tiles: bool):
    """(template name, its names dict, its entry) with each sensor/let typed
    in file order, as the original's env.Define does."""
    out = []
    for name in game["templates"]:
        entry = game.get(name, {})
        names = {}
        for slot, (_kind, var, text) in enumerate(entry.get("vars", [])):
            env = Env(names=names, templates=game["templates"], effects=False, tiles=tiles)
            t = check(parse(text), env, origin=f"{name}.{var}")
            names = dict(names)
            names[var] = (slot, t)
        out.append((name, names, entry))
    return out


def _cases():
    for gname, game in GAMES.items():
        tiles = game["tiles"]
        templates = game["templates"]
        for tname, names, entry in _template_envs(game, tiles):
            player = tname == game["player"]
            base = dict(names=names, templates=templates, tiles=tiles)
            if "policy" in entry:
                yield (f"{gname}.{tname}.policy", entry["policy"],
                       Env(effects=not player, **base), Type.ACTION)
            for k, alt in enumerate(entry.get("alternatives", [])):
                yield f"{gname}.{tname}.alt{k}", alt, Env(effects=False, **base), Type.ACTION
            for key in ("onUse", "onFrame"):
                if key in entry:
                    yield f"{gname}.{tname}.{key}", entry[key], Env(effects=True, **base), Type.VOID
            if "onCollision" in entry:
                yield (f"{gname}.{tname}.onCollision", entry["onCollision"],
                       Env(effects=True, binders=(Type.OBJECT,), **base), Type.VOID)
            for k, pat in enumerate(entry.get("patterns", [])):
                yield f"{gname}.{tname}.pattern{k}", pat, Env(effects=False, **base), None
        glob = Env(templates=templates, effects=True, tiles=tiles)
        if "onFrame" in game:
            yield f"{gname}.onFrame", game["onFrame"], glob, Type.VOID
        for k, line in enumerate(game.get("setup", [])):
            yield f"{gname}.setup{k}", line, glob, Type.VOID


CASES = list(_cases())


def test_case_count():
    # 14 games; every policy, alternative, handler, pattern, setup line
    assert len(GAMES) == 14
    assert len(CASES) > 120


@pytest.mark.parametrize("where,text,env,expected", CASES, ids=[c[0] for c in CASES])
def test_original_expression_checks_and_compiles(where, text, env, expected):
    node = parse(text, origin=where)
    t = check(node, env, expected, origin=where)
    if expected is Type.ACTION:
        assert t is Type.ACTION
    fn = compile_expr(node, env, origin=where)
    assert callable(fn)


def test_sensor_types():
    game = GAMES["Football"]
    envs = {n: names for n, names, _ in _template_envs(game, False)}
    a = envs["PlayerA"]
    assert a["a"][1] is Type.LIST
    assert a["ball"][1] is Type.OBJECT
    assert a["goalAhead"][1] is Type.BOOL
    assert a["friendAhead"][1] is Type.BOOL
    assert a["teamLeader"][1] is Type.OBJECT
    assert a["target"] == (11, Type.OBJECT)
    cat = {n: names for n, names, _ in _template_envs(GAMES["MouseCats"], False)}["Cat"]
    assert cat == {"prey": (0, Type.OBJECT), "timer": (1, Type.FLOAT), "chase": (2, Type.BOOL)}


def test_bad_commented_policy_fails():
    game = GAMES["Hide"]
    names = {n: nm for n, nm, _ in _template_envs(game, False)}["Ghost"]
    env = Env(names=names, templates=game["templates"])
    with pytest.raises(DslError, match="unknown name 'f075'"):
        check(parse(game["Ghost"]["bad"][0]), env, Type.ACTION)


def test_tile_games_need_tiles():
    game = GAMES["Lawnmower"]
    env = Env(templates=game["templates"], tiles=False)
    with pytest.raises(DslError, match="needs a game with tiles"):
        check(parse(game["Robot"]["policy"]), env, Type.ACTION)
    with pytest.raises(DslError, match="needs a game with tiles"):
        check(parse(game["Robot"]["onFrame"]), env.replace(effects=True), Type.VOID)


def test_npc_scripts_with_effects_refused_as_policies():
    names = {n: nm for n, nm, _ in _template_envs(GAMES["MouseCats"], False)}["Cat"]
    env = Env(names=names, templates=GAMES["MouseCats"]["templates"], effects=False)
    with pytest.raises(DslError, match="'=' has an effect"):
        check(parse(GAMES["MouseCats"]["Cat"]["policy"]), env, Type.ACTION)
