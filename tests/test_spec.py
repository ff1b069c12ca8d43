"""The game description language: valid specs load, broken ones fail with one
line naming the file, the path inside the YAML and what was expected."""
import pytest

from beyond_grid.registry import UnknownGame, find_spec, game_files, load_game_spec
from beyond_grid.spec import SpecError, parse_spec

GOOD = """
name: Tiny
arena: {size: [10, 10]}
objects:
  - name: bot
    shape: cylinder
    radius: 0.5
    character:
      speed: 2
      turn_rate: 90
      controller: policy
      sensors: {goal: {nearest: goal}}
  - name: goal
    shape: sphere
    radius: 0.3
    body: ghost
events:
  - on: contact
    between: [bot, goal]
    do: [{reward: 1}, {respawn: b}]
"""


def load(text=GOOD):
    return parse_spec(text, "tiny.yaml")


def error(text) -> str:
    with pytest.raises(SpecError) as info:
        parse_spec(text, "tiny.yaml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("tiny.yaml: ")
    return msg


def test_good_spec_loads_with_defaults():
    spec = load()
    assert spec.frames == 3600 and spec.seeds == 50
    assert spec.policy_object.name == "bot"
    goal = spec.object("goal")
    assert goal.body == "ghost" and goal.rays is False and goal.count == 1
    assert str(spec.signature().sensors["goal"]) == "object"
    assert not spec.has_use


def test_every_shipped_game_loads():
    files = game_files()
    assert {"Chase", "Pathfinding", "ButtonCheese"} <= set(files)
    for name in files:
        spec = load_game_spec(name)
        assert spec.reference and spec.trivial and spec.rules


@pytest.mark.parametrize("old, new, expected", [
    ("shape: sphere", "shape: cone",
     "tiny.yaml: objects[1].shape: unknown shape 'cone' (sphere, cylinder, capsule, cuboid)"),
    ("radius: 0.3", "radius: -1", "tiny.yaml: objects[1].radius: must be >= 0.01, got -1"),
    ("size: [10, 10]", "size: [10]", "tiny.yaml: arena.size: expected a pair [a, b], got 1 item(s)"),
    ("turn_rate: 90", "turn_rate: fast", "tiny.yaml: objects[0].character.turn_rate: expected a number, got 'fast'"),
    ("on: contact", "on: collide", "tiny.yaml: events[0].on: unknown trigger 'collide' (use, contact, frame, start)"),
    ("between: [bot, goal]", "between: [bot, gaol]",
     "tiny.yaml: events[0]: unknown object kind 'gaol' (bot, goal)"),
    ("{respawn: b}", "{respawn: c}", "tiny.yaml: events[0].do[1].respawn: unknown object 'c' (here: a, b, bot, goal)"),
    ("{reward: 1}", "{prize: 1}", "tiny.yaml: events[0].do[0]: unknown effect 'prize'"),
    ("sensors: {goal: {nearest: goal}}", "sensors: {goal: {nearest: goal, near: 2}}",
     "tiny.yaml: objects[0].character.sensors.goal.near: unknown key (did you mean 'nearest'?)"),
    ("body: ghost", "body: ghostly", "tiny.yaml: objects[1].body: unknown body 'ghostly' (dynamic, static, ghost)"),
])
def test_broken_specs_name_file_path_and_problem(old, new, expected):
    text = GOOD.replace(old, new)
    assert text != GOOD
    msg = error(text)
    assert msg.startswith(expected), msg


def test_npc_program_is_type_checked_against_its_sensors():
    text = GOOD.replace("""  - name: goal
    shape: sphere""", """  - name: cat
    shape: cylinder
    radius: 0.4
    character:
      speed: 1
      turn_rate: 90
      controller: {program: "(goto mouse)"}
      sensors: {bot: {nearest: bot}}
  - name: goal
    shape: sphere""")
    msg = error(text)
    assert "objects[1].character.controller.program" in msg
    assert "unknown name 'mouse'" in msg and "bot: object" in msg


def test_reference_policy_is_checked():
    msg = error(GOOD + 'reference: "(goto goal"\n')
    assert msg.startswith("tiny.yaml: reference:1:11: unclosed '('")


def test_structural_errors():
    assert "no object has 'controller: policy'" in error(GOOD.replace("controller: policy", "controller: {builtin: wander}"))
    assert "duplicate object name 'bot'" in error(GOOD.replace("name: goal", "name: bot"))
    assert "not valid YAML" in error("name: [unclosed\n")
    assert "expected a mapping, got a list" in error("- 1\n- 2\n")
    assert "missing required key 'objects'" in error("name: X\narena: {size: [5, 5]}\n")
    assert "unknown key" in error(GOOD + "colour_scheme: dark\n")
    assert "a character's body must be dynamic" in error(
        GOOD.replace("    shape: cylinder\n    radius: 0.5\n", "    shape: cylinder\n    radius: 0.5\n    body: static\n"))
    assert "pool (0) must be at least count (1)" in error(GOOD.replace("body: ghost", "body: ghost\n    pool: 0"))
    assert "is outside the arena" in error(GOOD.replace("body: ghost", "body: ghost\n    spawn: {at: [50, 0]}"))
    assert "a wall must be horizontal" in error(GOOD + "level:\n  - walls: [[0, 0, 3, 3]]\n")


def test_yaml_12_booleans_keep_on_as_a_key():
    spec = load(GOOD + "rules: 'yes, on and off stay words'\n")
    assert spec.rules.startswith("yes")
    assert spec.events[0].trigger == "contact"


def test_unknown_game_suggests_the_closest():
    with pytest.raises(UnknownGame, match=r"unknown game 'chsae' \(did you mean 'Chase'\?\); games: "):
        find_spec("chsae")
    assert find_spec("CHASE").name == "chase.yaml"
    with pytest.raises(UnknownGame, match="no such spec file"):
        find_spec("missing/thing.yaml")
