"""The game description language: the 14 games load as the original defines
them; a broken spec fails with ONE line naming the file, the path inside the
YAML and what is wrong."""
import pytest

from beyond_grid.registry import UnknownGame, find_spec, game_files, game_names, load_game_spec
from beyond_grid.spec import SpecError, parse_spec
from dsl.types import Type

GOOD = """
name: Tiny
arena: [8, 6]
player: Bot
level:
  - for: 3
    do: [{apply: [AAA, WWW]}]
  - markov: [[AW/WA, AA/WA]]
  - par: [W, S]
templates:
  Bot:
    shape: [cylinder, 0.5, 0.3]
    color: "442434"
    sensors:
      goal: {expr: "(closest self Goal all)", required: true}
      touching: "(near self goal)"
    let:
      timer: "(uniform 0 10)"
    functions: [raydist]
    patterns: ["(== none goal)", "(dir goal)"]
    on_collision: "(if (Goal #0) (seq (destroy #0) (reward 1.0) (create Goal)))"
    policy: "(goto goal)"
  Goal:
    shape: [sphere, 0.4]
on_frame: "(foreach Bot (reward 0.0))"
setup:
  - "(create Bot)"
  - "(position (create Goal) 1 2)"
policies:
  original_alternatives: ["(go (dir self))"]
"""


def load(text=GOOD):
    return parse_spec(text, "tiny.yaml")


def error(text) -> str:
    with pytest.raises(SpecError) as info:
        parse_spec(text, "tiny.yaml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("tiny.yaml: "), msg
    return msg


def edit(old, new, text=GOOD):
    assert old in text, old
    return text.replace(old, new, 1)


# --- a good spec -----------------------------------------------------------------

def test_good_spec_loads_with_defaults():
    spec = load()
    assert spec.name == "Tiny" and spec.file == "tiny.yaml" and spec.source == GOOD
    assert (spec.width, spec.height) == (8.0, 6.0)
    assert spec.frames == 3600 and spec.seeds == (3, 4, 5, 6, 7)       # the original's 5 seeds from 3
    assert spec.search == {"length": 10, "max_length": 10, "min_length": 1}
    assert spec.player == "Bot" and spec.player_template.index == 0
    assert spec.template_names == ("Bot", "Goal")
    goal = spec.template("Goal")
    assert goal.shape.kind == "sphere" and goal.radius == pytest.approx(0.2)
    assert goal.speed == 1.0 and goal.hp == 1.0 and not goal.passable and goal.script is None
    bot = spec.player_template
    assert bot.shape.size == (0.5, 0.3) and bot.radius == pytest.approx(0.25) and bot.color == "442434"
    assert [s.name for s in bot.sensors] == ["goal", "touching"] and bot.required == ("goal",)
    assert [(s.slot, s.type) for s in bot.sensors] == [(0, Type.OBJECT), (1, Type.BOOL)]
    assert [(v.name, v.slot, v.type) for v in bot.lets] == [("timer", 2, Type.FLOAT)]
    assert bot.functions == ("raydist",) and len(bot.patterns) == 2
    assert bot.template_names == goal.template_names == ("Bot", "Goal")
    assert not bot.tiles and not spec.uses_physics and not spec.has_use
    assert len(spec.setup) == 2 and spec.on_frame is not None
    assert spec.policies["original"] == "(goto goal)" == spec.policies["reference"]
    assert spec.policies["trivial"] == "(go (dir self))"
    assert spec.policies["original_alternatives"] == ["(go (dir self))"]
    assert [r.op for r in spec.level] == ["for", "markov", "par"]
    assert spec.level[0].count == 3 and spec.level[0].body[0].rules == (("AAA", "WWW"),)
    assert spec.heldout_seeds(3) == [1000, 1001, 1002]


def test_default_shape_is_the_unit_cuboid():
    spec = load(edit("  Goal:\n    shape: [sphere, 0.4]\n", "  Goal:\n    speed: 0.5\n"))
    g = spec.template("Goal")
    assert g.shape.kind == "cuboid" and g.shape.size == (1.0, 1.0, 1.0) and g.shape.box


def test_tiles_and_physics_come_from_the_scripts():
    spec = load(edit('on_frame: "(foreach Bot (reward 0.0))"', "on_frame: '(par \"E\" \"G\")'"))
    assert spec.tiles and all(t.tiles for t in spec.templates)
    spec = load(edit('    policy: "(goto goal)"', '    on_use: "(throw self dir)"\n    policy: "(goto goal)"'))
    assert spec.uses_physics and spec.has_use
    spec = load(edit("functions: [raydist]", "functions: [raydist, tile]"))
    assert spec.tiles


# --- the 14 games ------------------------------------------------------------------

GAMES = {   # name: (player, templates, seeds, arena, frames, length, max_length)
    "ButtonCats": ("Mouse", ("Button", "Mouse", "Cat"), 5, (9, 9), 3600, 17, 19),
    "ButtonCheese": ("Mouse", ("Cheese", "Button", "Mouse"), 50, (8, 8), 3600, 10, 19),
    "ButtonCheeseCats": ("Mouse", ("Cheese", "Button", "Mouse", "Cat"), 5, (9, 9), 3600, 10, 18),
    "Chase": ("Robot", ("Button", "Robot"), 50, (9, 9), 3600, 15, 21),
    "Dodgeball": ("Thrower", ("Ball", "Citizen", "Thrower"), 10, (12, 12), 3600, 16, 22),
    "Football": ("PlayerB", ("GoalA", "GoalB", "Ball", "PlayerA", "PlayerB"), 5, (28, 20), 10800, 8, 10),
    "Hide": ("Ghost", ("Citizen", "Ghost"), 50, (16, 16), 3600, 13, 19),
    "Lawnmower": ("Robot", ("Robot",), 50, (12, 12), 3600, 18, 25),
    "MouseCats": ("Mouse", ("Mouse", "Cat"), 50, (9, 9), 3600, 17, 23),
    "MouseCheeseCats": ("Mouse", ("Cheese", "Mouse", "Cat"), 5, (9, 9), 3600, 17, 20),
    "Pathfinding": ("Robot", ("Cheese", "Robot"), 5, (16, 16), 3600, 10, 20),
    "ProtectTheChild": ("Parent", ("Sweet", "Child", "Parent"), 50, (12, 12), 3600, 10, 23),
    "Seek": ("Robot", ("Cheese", "Robot"), 50, (16, 16), 3600, 14, 19),
    "Vacuum": ("Robot", ("Robot",), 50, (12, 12), 3600, 20, 29),
}

SENSORS = {   # the player's sensors, in order, as the original names them
    "ButtonCats": ["button", "cat", "n"], "ButtonCheese": ["cheese", "button", "n"],
    "ButtonCheeseCats": ["cheese", "button", "cat", "n"], "Chase": ["goal"],
    "Dodgeball": ["target", "ball", "targetAhead"],
    "Football": ["a", "ball", "home", "goal", "goalAhead", "friendAhead", "empty"],
    "Hide": ["citizen"], "Lawnmower": [], "MouseCats": ["cat"], "MouseCheeseCats": ["cheese", "cat"],
    "Pathfinding": ["goal", "s"], "ProtectTheChild": ["child", "sweet", "empty"], "Seek": ["goal"],
    "Vacuum": [],
}

FUNCTIONS = {
    "ButtonCats": ("turn", "raydist", "rundist"), "ButtonCheese": ("raydist",),
    "ButtonCheeseCats": ("raydist", "turn", "rundist"), "Chase": ("raydist",), "Dodgeball": ("aligned",),
    "Football": (), "Hide": ("raydist", "gap", "turn"), "Lawnmower": ("tile", "raydist"),
    "MouseCats": ("raydist", "turn", "rundist"), "MouseCheeseCats": ("turn", "raydist", "rundist"),
    "Pathfinding": ("raydist", "gap"), "ProtectTheChild": (), "Seek": ("tile", "raydist", "gap"),
    "Vacuum": ("raydist",),
}


@pytest.fixture(scope="module")
def specs():
    return {n: load_game_spec(n) for n in game_names()}


def test_all_fourteen_games_are_shipped():
    assert set(game_files()) == set(GAMES)


@pytest.mark.parametrize("name", sorted(GAMES))
def test_game_loads_as_the_original_defines_it(specs, name):
    spec = specs[name]
    player, templates, seeds, arena, frames, length, max_length = GAMES[name]
    assert spec.player == player and spec.player_template.name == player
    assert spec.template_names == templates
    assert spec.seeds == tuple(range(3, 3 + seeds))
    assert (spec.width, spec.height) == arena and spec.frames == frames
    assert spec.search["length"] == length and spec.search["max_length"] == max_length
    me = spec.player_template
    assert [s.name for s in me.sensors] == SENSORS[name]
    assert me.functions == FUNCTIONS[name]
    assert me.script is not None and spec.policies["original"]
    for key in ("original", "reference", "trivial"):
        assert isinstance(spec.policies[key], str) and spec.policies[key].startswith("(")
    assert isinstance(spec.policies["original_alternatives"], list)
    assert spec.summary and spec.rules and "\n" not in spec.summary
    assert spec.setup, name
    for t in spec.templates:
        assert t.template_names == templates and len(t.color) == 6
        assert [s.slot for s in t.sensors] + [v.slot for v in t.lets] == list(range(t.slots))


def test_game_details_follow_the_original_files(specs):
    mc = specs["MouseCats"]
    assert mc.policies["original"].startswith("(if (< constant (rundist (dir self) Cat))")
    assert len(mc.policies["original_alternatives"]) == 2
    cat = mc.template("Cat")
    assert cat.speed == 0.8 and [v.name for v in cat.lets] == ["timer", "chase"]
    assert cat.script is not None and cat.sensors[0].name == "prey"
    assert mc.template("Mouse").shape.size == (0.3,) and mc.template("Mouse").radius == pytest.approx(0.15)
    assert [r.op for r in mc.level] == ["apply", "markov"] and mc.on_frame is not None
    assert len(mc.setup) == 2 and "12" in str(mc.setup[1])
    assert specs["ButtonCheese"].player_template.required == ("cheese", "button")
    assert specs["ButtonCheese"].policies["original"] == "(go dir)"
    assert specs["Seek"].player_template.sensors[0].visual
    assert specs["Seek"].tiles and specs["Lawnmower"].tiles and specs["Vacuum"].tiles
    assert not specs["MouseCats"].tiles                        # the checkered floor is decoration only
    assert {n for n, s in specs.items() if s.uses_physics} == {"Dodgeball", "Football", "ProtectTheChild"}
    assert {n for n, s in specs.items() if s.has_use} == {"Dodgeball", "Football", "ProtectTheChild"}
    ptc = specs["ProtectTheChild"]
    assert ptc.template("Sweet").passable and ptc.template("Parent").passable
    assert not ptc.template("Child").passable
    fb = specs["Football"]
    assert fb.template("GoalA").shape.kind == "cuboid" and fb.template("GoalA").shape.size == (0.4, 4.0, 2.0)
    assert len(fb.template("PlayerA").sensors) == 11 and fb.template("PlayerA").lets[0].name == "target"
    assert fb.player_template.sensors[0].type == Type.LIST
    assert specs["Chase"].search["min_length"] == 21
    hide = specs["Hide"]
    assert hide.level[0].op == "for" and hide.level[0].count == 12
    assert hide.level[0].body[0].rules == (("AAAAA/AAAAA", "AAAAA/WWWWW"),)
    assert specs["ButtonCheeseCats"].policies["original_alternatives"][0] == "(go (dir self))"


def test_find_spec():
    assert find_spec("mousecats").name == "mousecats.yaml"
    assert find_spec("MouseCats") == find_spec("mousecats")
    with pytest.raises(UnknownGame, match="did you mean 'MouseCats'"):
        find_spec("MouseCat")


# --- broken specs: one line, file and path ----------------------------------------------

@pytest.mark.parametrize("old,new,where,what", [
    # unknown keys
    ("name: Tiny", "name: Tiny\ncolour: red", "colour", "unknown key"),
    ("    color: \"442434\"", "    colour: \"442434\"", "templates.Bot.colour", "did you mean 'color'"),
    ("required: true}", "required: true, hidden: true}", "templates.Bot.sensors.goal.hidden", "unknown key"),
    ("  - par: [W, S]", "  - par: [W, S]\n    do: []", "level[2].do", "unknown key"),
    ("policies:\n", "policies:\n  best: \"(goto goal)\"\n", "policies.best", "unknown key"),
    # wrong value types
    ("arena: [8, 6]", "arena: [8]", "arena", "expected [width, height]"),
    ("arena: [8, 6]", "arena: [8.5, 6]", "arena[0]", "whole number"),
    ("arena: [8, 6]", "arena: big", "arena", "expected a list"),
    ("name: Tiny", "name: Tiny\nseeds: 0", "seeds", "must be >= 1"),
    ("name: Tiny", "name: Tiny\nframes: many", "frames", "expected an integer"),
    ("    color: \"442434\"", "    color: 442434", "templates.Bot.color", "six hex digits"),
    ("    color: \"442434\"", "    color: \"442434\"\n    speed: fast", "templates.Bot.speed", "expected a number"),
    ("    color: \"442434\"", "    color: \"442434\"\n    passable: 1", "templates.Bot.passable", "true or false"),
    ("shape: [sphere, 0.4]", "shape: [cone, 0.4]", "templates.Goal.shape[0]", "unknown shape 'cone'"),
    ("shape: [sphere, 0.4]", "shape: [sphere, 0.4, 1]", "templates.Goal.shape", "sphere takes 1 size"),
    ("shape: [sphere, 0.4]", "shape: [sphere, -1]", "templates.Goal.shape[1]", "must be > 0"),
    ("name: Tiny", "name: Tiny\nsearch: {length: 5, min_length: 12}", "search.min_length", "above max_length"),
    ("functions: [raydist]", "functions: [raydist, teleport]", "templates.Bot.functions[1]", "unknown function"),
    ("functions: [raydist]", "functions: [raydist, reward]", "templates.Bot.functions[1]", "has an effect"),
    ("functions: [raydist]", "functions: [raydist, raydist]", "templates.Bot.functions[1]", "twice"),
    # names
    ("player: Bot", "player: Dog", "player", "unknown template 'Dog'"),
    ("      touching: \"(near self goal)\"", "      Goal: \"(near self goal)\"", "templates.Bot.sensors.Goal",
     "template's name"),
    ("      timer: \"(uniform 0 10)\"", "      touching: \"(uniform 0 10)\"", "templates.Bot.let.touching", "already"),
    ("      timer: \"(uniform 0 10)\"", "      near: \"(uniform 0 10)\"", "templates.Bot.let.near", "construct"),
    # bad level rules
    ("{apply: [AAA, WWW]}", "{apply: [AAA, WW]}", "level[0].do[0].apply", "differ in shape"),
    ("{apply: [AAA, WWW]}", "{apply: [AXA, WWW]}", "level[0].do[0].apply", "unknown tile code 'X'"),
    ("{apply: [AAA, WWW]}", "{apply: [AAA/AA, WWW/WW]}", "level[0].do[0].apply", "same length"),
    ("  - par: [W, S]", "  - par: [WW, SS]", "level[2].par", "one tile code"),
    ("  - par: [W, S]", "  - fill: [W, S]", "level[2].fill", "unknown key"),
    ("  - for: 3\n", "  - for: -1\n", "level[0].for", "must be >= 0"),
    ("  - markov: [[AW/WA, AA/WA]]", "  - markov: []", "level[1].markov", "at least 1"),
    ("  - markov: [[AW/WA, AA/WA]]", "  - markov: [AW/WA, AA/WA]", "level[1].markov[0]", "expected a list"),
    # DSL text that does not parse
    ("    policy: \"(goto goal)\"", "    policy: \"(goto goal\"", "templates.Bot.policy", "unclosed"),
    ("  - \"(create Bot)\"", "  - \"(create Bot))\"", "setup[0]", "unexpected ')'"),
])
def test_broken_specs_name_file_path_and_problem(old, new, where, what):
    msg = error(edit(old, new))
    assert f"tiny.yaml: {where}" in msg, msg
    assert what in msg, msg


@pytest.mark.parametrize("old,new,where,what", [
    # scripts that do not type-check
    ("    policy: \"(goto goal)\"", "    policy: \"(goto 2.5)\"", "templates.Bot.policy", ""),
    ("    policy: \"(goto goal)\"", "    policy: \"(go goal)\"", "templates.Bot.policy", ""),
    ("    policy: \"(goto goal)\"", "    policy: \"(goto cat)\"", "templates.Bot.policy", "unknown name 'cat'"),
    # a player's policy has no effects
    ("    policy: \"(goto goal)\"", "    policy: \"(seq (reward 1.0) (goto goal))\"", "templates.Bot.policy", ""),
    # a policy is an action
    ("    policy: \"(goto goal)\"", "    policy: \"(near self goal)\"", "templates.Bot.policy", "action"),
    ("  - \"(create Bot)\"", "  - \"(create Dog)\"", "setup[0]", "Dog"),
    ("(if (Goal #0) (seq", "(if (Goal #1) (seq", "templates.Bot.on_collision", ""),
    ("on_frame: \"(foreach Bot (reward 0.0))\"", "on_frame: \"(reward goal)\"", "on_frame", ""),
    # sensors: of a type a slot cannot hold, declared types, only earlier sensors in scope
    ("      touching: \"(near self goal)\"", "      touching: \"(go dir)\"", "templates.Bot.sensors.touching",
     "sensor 'touching' is of type action"),
    ("      touching: \"(near self goal)\"", "      touching: {expr: \"(near self goal)\", type: float}",
     "templates.Bot.sensors.touching", "declared float"),
    ("      goal: {expr: \"(closest self Goal all)\", required: true}\n      touching: \"(near self goal)\"",
     "      touching: \"(near self goal)\"\n      goal: {expr: \"(closest self Goal all)\", required: true}",
     "templates.Bot.sensors.touching", "goal"),
    # tiles only in a game with a tile layer
    ("policies:\n", "policies:\n  reference: \"(if (tile (dir self)) (goto goal) (go dir))\"\n",
     "policies.reference", "tile"),
    ("patterns: [\"(== none goal)\", \"(dir goal)\"]", "patterns: [\"(== none gaol)\"]",
     "templates.Bot.patterns[0]", "gaol"),
])
def test_ill_typed_scripts_name_file_path_and_problem(old, new, where, what):
    msg = error(edit(old, new))
    assert f"tiny.yaml: {where}" in msg, msg
    assert what in msg, msg


def test_yaml_and_file_errors_are_one_line(tmp_path):
    msg = error("name: [unclosed\n")
    assert "not valid YAML" in msg
    assert "line 2, column 1: not valid YAML: the key 'name' is given twice" in error("name: A\nname: B\n")
    from beyond_grid.specio import load_yaml
    assert load_yaml("a: {<<: {x: 1, y: 1}, y: 2}\n", "f") == {"a": {"x": 1, "y": 2}}     # merges still merge
    assert "missing required key 'templates'" in error("name: Tiny\nplayer: Bot\n")
    assert "templates: a game needs at least one template" in error("name: Tiny\nplayer: Bot\ntemplates: {}\n")
    from beyond_grid.spec import load_spec
    with pytest.raises(SpecError, match="cannot read"):
        load_spec(tmp_path / "missing.yaml")
    p = tmp_path / "tiny.yaml"
    p.write_text(GOOD)
    assert load_spec(p).file == "tiny.yaml"


def test_a_player_needs_a_policy():
    msg = error(edit("    policy: \"(goto goal)\"\n", ""))
    assert "templates.Bot.policy" in msg and "needs a policy" in msg


def test_every_script_of_every_game_compiles(specs):
    from dsl import compile_expr, parse
    for name, spec in specs.items():
        for t in spec.templates:
            progs = [(x.expr, t.env(effects=False)) for x in t.sensors]
            progs += [(v.init, t.env(effects=False)) for v in t.lets]
            progs += [(t.script, t.env(effects=t.name != spec.player)),
                      (t.on_collision, t.env((Type.OBJECT,))), (t.on_use, t.env()), (t.on_frame, t.env())]
            for node, env in progs:
                if node is not None:
                    assert callable(compile_expr(node, env)), (name, t.name, str(node))
        me = spec.player_template.env(effects=False)
        for key in ("original", "reference", "trivial"):
            assert callable(compile_expr(parse(spec.policies[key]), me)), (name, key)


def test_named_policies_the_active_one_and_the_alternatives_by_number():
    from beyond_grid.registry import load_game_spec
    spec = load_game_spec("Lawnmower")
    alts = spec.policies["original_alternatives"]
    assert spec.policy_names() == ["original", "original:2", "original:3", "reference", "trivial"]
    assert spec.named_policy("original") == spec.policies["original"]
    assert spec.named_policy("original:1") == spec.policies["original"]
    assert [spec.named_policy(f"original:{k}") for k in (2, 3)] == alts
    assert spec.named_policy("(goto cat)") is None and spec.named_policy("original2") is None
    with pytest.raises(SpecError, match=r"^Lawnmower has no policy original:4; its file keeps original, "
                                        r"original:2, original:3$"):
        spec.named_policy("original:4")
