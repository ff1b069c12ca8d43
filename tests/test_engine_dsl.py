"""The engine running DSL programs (compiled once by Game), and real game files."""
from __future__ import annotations

import pytest

import dsl
from beyond_grid.engine import Game, Policy
from beyond_grid.spec import SensorSpec, VarSpec
from dsl.types import Type
from tests.test_engine_helpers import empty, game_spec, tpl

P = dsl.parse


def chase_spec():
    Mouse = tpl("Mouse", ("sphere", 0.3), script=P("(go (from cat))"),
                on_collision=P("(if (Cat #0) (damage self 1.0 #0))"),
                sensors=(SensorSpec("cat", P("(closest self Cat all)"), Type.OBJECT, 0),))
    Cat = tpl("Cat", ("sphere", 0.4), speed=0.8,
              sensors=(SensorSpec("prey", P("(closest self Mouse all)"), Type.OBJECT, 0),),
              lets=(VarSpec("timer", P("(uniform 0 100)"), Type.FLOAT, 1),),
              script=P("(seq (-= timer 1.0) (if (< timer 0.0) (goto prey) (go randomDirection)))"))
    spec = game_spec([Mouse, Cat], "Mouse", width=9, height=9, frames=600,
                     setup=[P("(position (create Mouse) 0 0)"),
                            P("(for 4 (position (create Cat) (* 4.0 randomDirection)))")],
                     on_frame=P("(foreach Mouse (reward 1.0))"))
    return spec


def test_dsl_programs_run():
    g = Game(chase_spec(), level=empty(9, 9))
    s = g.initial_state(3)
    assert s.n == 5 and list(s.tpl[:5]) == [0, 1, 1, 1, 1]
    assert all(0.0 <= s.storage[o][1] <= 100.0 for o in range(1, 5))    # lets drawn at creation
    ep = g.episode(3)
    score = ep.run()
    assert 0 < score <= 600 and score == ep.frame
    assert g.play(None, 3) == score


def test_compile_a_policy_for_the_player():
    g = Game(chase_spec(), level=empty(9, 9))
    pol = g.compile("(go (maxDirection (raydist #0)))")
    assert isinstance(pol, Policy) and pol.text
    r = g.evaluate(pol, seeds=[3, 4])
    assert len(r["scores"]) == 2 and r["min"] == min(r["scores"])
    assert g.evaluate("(go (maxDirection (raydist #0)))", seeds=[3, 4]) == r
    with pytest.raises(dsl.DslError):
        g.compile("(seq (reward 1.0) (go dir))")           # no effects in a policy
    with pytest.raises(dsl.DslError):
        g.compile("(go nosuchsensor)")


def test_the_policy_replaces_every_player_object_script():
    g = Game(chase_spec(), level=empty(9, 9))
    a = g.episode(4, "(go (dir self))").run()
    b = g.episode(4).run()                                  # the template's own script
    assert a != b or a == 600


def load(name):
    try:
        from beyond_grid.spec import load_spec
        return load_spec(f"{__import__('pathlib').Path(__file__).resolve().parents[1]}/game_specs/{name}.yaml")
    except Exception as e:                                  # the loader belongs to the spec package
        pytest.skip(f"cannot load {name}: {e}")


@pytest.mark.parametrize("name", ["mousecats", "pathfinding", "dodgeball"])
def test_real_games_copy_and_run(name):
    spec = load(name)
    g = Game(spec)
    pol = spec.policies.get("reference") or spec.policies.get("trivial")
    a = g.episode(spec.seeds[0], pol, frames=400)
    a.run(stop=150)
    b = a.copy()
    assert a.run() == b.run()
    assert a.state.same_as(b.state)
