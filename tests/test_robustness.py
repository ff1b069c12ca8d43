"""Any depth, any size: a program nested thousands of levels deep, an
else-if chain of 10^5 arms, a YAML spec nested thousands of levels deep or
megabytes long give one line naming where (DslError / SpecError; exit status
2 on the command line), never a RecursionError or a traceback."""
import subprocess
import sys
from pathlib import Path

import pytest

from beyond_grid.registry import load_game_spec
from beyond_grid.spec import parse_spec
from beyond_grid.specio import MAX_SPEC_BYTES, MAX_YAML_DEPTH, SpecError
from dsl import DslError, check, compile_expr, parse
from dsl.syntax import MAX_DEPTH

ROOT = Path(__file__).resolve().parents[1]
MOUSECATS = (ROOT / "game_specs" / "mousecats.yaml").read_text()


def deep(n: int) -> str:
    return "(go " + "(left " * n + "(to cat)" + ")" * n + ")"


def chain(n: int) -> str:
    return "(if " + " ".join(["(< 1 2) (go (dir self))"] * n) + " (go (dir cat)))"


def one_line(err: Exception) -> str:
    text = err.one_line() if isinstance(err, DslError) else str(err)
    assert "\n" not in text and text
    return text


@pytest.fixture(scope="module")
def game():
    from beyond_grid.engine import Game
    return Game(load_game_spec("MouseCats"))


@pytest.mark.parametrize("n", [MAX_DEPTH, 3000, 10 ** 5])
def test_a_deep_program_is_one_line_in_parse(n):
    with pytest.raises(DslError) as e:
        parse(deep(n), origin="deep.dsl")
    msg = one_line(e.value)
    assert msg.startswith("deep.dsl:1:") and f"more than {MAX_DEPTH} levels" in msg


def test_a_program_at_the_depth_cap_parses_checks_compiles_and_runs(game):
    text = deep(MAX_DEPTH - 3)          # go, the lefts and to: the cap exactly
    assert parse(text).size == MAX_DEPTH         # go, the lefts, to and cat
    policy = game.compile(text)
    assert game.play(policy, game.spec.seeds[0]) >= 0


@pytest.mark.parametrize("n", [3000, pytest.param(20000, marks=pytest.mark.slow)])
def test_a_long_else_if_chain_is_one_line_not_a_recursion(game, n):
    # the parens nest two deep, the desugared tree n deep: check/compile refuse it
    with pytest.raises(DslError) as e:
        game.compile(chain(n), origin="chain.dsl")
    assert one_line(e.value).startswith("chain.dsl")


def test_a_moderate_else_if_chain_works(game):
    policy = game.compile(chain(60))
    assert game.play(policy, game.spec.seeds[0]) >= 0


def test_check_and_compile_of_a_hand_built_deep_tree():
    from dsl.env import Env
    from dsl.syntax import Node
    from dsl.types import Type
    node = Node("to", (Node("cat"),))
    for _ in range(3000):
        node = Node("left", (node,))
    node = Node("go", (node,))
    env = Env(names={"cat": (0, Type.OBJECT)}, templates=("Mouse", "Cat"))
    for fn in (lambda: check(node, env, expected=Type.ACTION), lambda: compile_expr(node, env)):
        with pytest.raises(DslError) as e:
            fn()
        one_line(e.value)


def test_a_wide_program_works(game):
    text = "(seq " + " ".join(["(go (dir self))"] * 3000) + ")"
    assert game.play(game.compile(text), game.spec.seeds[0]) >= 0


# --- specs --------------------------------------------------------------------------

@pytest.mark.parametrize("text", [
    "name: X\narena: " + "[" * 3000 + "]" * 3000 + "\n",
    "name: X\narena: " + "[" * 10 ** 5 + "]" * 10 ** 5 + "\n",
    "name: X\narena: " + "{a: " * 3000 + "1" + "}" * 3000 + "\n",
    "name: X\nsetup:\n" + "".join(" " * i + "- \n" for i in range(1, 600)),
    "name: X\nsetup:\n" + "".join(" " * i + f"k{i}:\n" for i in range(1, 600)),
], ids=["flow-list-3000", "flow-list-1e5", "flow-map-3000", "block-list", "block-map"])
def test_a_deeply_nested_spec_is_one_line(text):
    with pytest.raises(SpecError) as e:
        parse_spec(text, "deep.yaml")
    msg = one_line(e.value)
    assert msg.startswith("deep.yaml: line ") and f"more than {MAX_YAML_DEPTH} levels" in msg


def test_a_huge_spec_is_one_line():
    with pytest.raises(SpecError, match="at most"):
        parse_spec(MOUSECATS + "\n# " + "x" * (MAX_SPEC_BYTES + 1) + "\n", "huge.yaml")


def test_a_spec_just_under_the_size_limit_loads():
    text = MOUSECATS + "\n# " + "x" * (MAX_SPEC_BYTES - len(MOUSECATS) - 100) + "\n"
    assert parse_spec(text, "big.yaml").name == "MouseCats"


def test_yaml_aliases_are_refused():
    bomb = "a: &a [x, x, x]\nb: [*a, *a, *a]\n"
    with pytest.raises(SpecError, match="aliases"):
        parse_spec(bomb, "bomb.yaml")


def test_a_deep_script_in_a_spec_names_its_place():
    text = MOUSECATS.replace('policy: "', 'policy: "' + "(left " * 3000, 1)
    with pytest.raises(SpecError) as e:
        parse_spec(text, "m.yaml")
    assert one_line(e.value).startswith("m.yaml: templates.Mouse.policy:1:")


# --- the command lines ------------------------------------------------------------------

def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.mark.parametrize("n", [3000, pytest.param(10 ** 5, marks=pytest.mark.slow)])
def test_cli_deep_policy_exits_2_with_one_line(tmp_path, n):
    prog = tmp_path / "deep.dsl"
    prog.write_text(deep(n))
    r = run(sys.executable, "-m", "beyond_grid_cli", "play", "MouseCats", "--policy", f"@{prog}", "--seeds", "1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "levels deep" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and str(prog) in r.stderr
    r = run(sys.executable, "-m", "dsl", "check", f"@{prog}", "--sensor", "cat:object")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "levels deep" in r.stderr, r.stderr


def test_cli_long_chain_exits_2_with_one_line(tmp_path):
    prog = tmp_path / "chain.dsl"
    prog.write_text(chain(3000))
    r = run(sys.executable, "-m", "beyond_grid_cli", "play", "MouseCats", "--policy", f"@{prog}", "--seeds", "1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("body", ["[" * 3000 + "]" * 3000, "x" * (MAX_SPEC_BYTES + 10)])
def test_cli_deep_or_huge_spec_exits_2_with_one_line(tmp_path, body):
    spec = tmp_path / "bad.yaml"
    spec.write_text("name: X\narena: " + body + "\n")
    r = run(sys.executable, "-m", "beyond_grid_cli", "describe", str(spec))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "bad.yaml: " in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
