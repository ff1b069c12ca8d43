"""A copied state goes on exactly as the original; runs are deterministic
(in this process and a fresh one); every draw is the state's generator's."""
from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from beyond_grid.engine import Game
from dsl.types import Type
from tests.test_engine_helpers import Lv, game_spec, let, sensor, tpl, wander

ROOT = Path(__file__).resolve().parents[1]


def busy_spec(frames=400):
    """Wanderers bumping into each other and into walls, a cheese eaten and
    re-created on contact, a ball picked up and thrown, rewards, tiles."""
    def eat(rt, me, b=()):
        other = b[0]
        if rt.template_of(other) == 1:                  # a Cheese
            rt.destroy(other)
            rt.reward(1.0)
            rt.create(1)
        elif rt.template_of(other) == 2 and rt.equipped(me) < 0:   # the Ball
            rt.put_on(other, me)

    def paint(rt, me, b=()):
        if rt.change_tile(me, "E"):
            rt.reward(0.01)

    def use(rt, me, b=()):
        rt.throw(me, *rt.heading(me))

    def mouse_script(rt, me, b=()):
        if rt.equipped(me) >= 0 and rt.uniform(me, 0.0, 1.0) < 0.05:
            return (0, True, *rt.heading(me))
        return wander(rt, me, b)

    def nearest_cheese(rt, me, b=()):
        best, bd = -1, 1000.0
        for o in rt.objects():
            if rt.template_of(o) == 1:
                d = rt.body_gap(me, o)
                if d < bd:
                    best, bd = o, d
        return best

    Mouse = tpl("Mouse", ("sphere", 0.3), script=mouse_script, on_collision=eat, on_frame=paint,
                on_use=use, sensors=(sensor("cheese", nearest_cheese, Type.OBJECT, 0),),
                lets=(let("t", lambda rt, me, b=(): rt.uniform(me, 0, 10), Type.FLOAT, 1),))
    Cheese = tpl("Cheese", ("cylinder", 0.3, 0.2))
    Ball = tpl("Ball", ("sphere", 0.3), passable=True)
    Cat = tpl("Cat", ("cuboid", 0.5, 0.3, 0.4), speed=0.8, script=wander)

    def init(rt, me, b=()):
        mice = [rt.create(0) for _ in range(3)]
        for _ in range(4):
            rt.create(1)
        ball = rt.create(2)
        rt.set_position(ball, *rt.pos(mice[0]))
        rt.put_on(ball, mice[0])
        for _ in range(5):
            rt.create(3)

    return game_spec([Mouse, Cheese, Ball, Cat], "Mouse", width=10, height=10, setup=[init],
                     on_frame=lambda rt, me, b=(): rt.reward(0.001), frames=frames, physics=True)


def busy_level():
    solid = np.zeros((10, 10), dtype=bool)
    solid[3, 2:6] = True
    solid[6:9, 7] = True
    return Lv(solid)


def policies():
    """A few random policies for the player (deterministic functions of the engine's draws)."""
    def p0(rt, me, b=()):
        return wander(rt, me, b)

    def p1(rt, me, b=()):
        c = rt.load(me, 0)
        if c >= 0:
            x, y = rt.pos(c)
            sx, sy = rt.pos(me)
            return (1, False, x - sx, y - sy)
        return (1, False, *rt.random_direction(me))

    def p2(rt, me, b=()):
        d = rt.sweep(me, *rt.heading(me))
        if d < 1.0:
            return (1, False, *rt.random_direction(me))
        if rt.coin(me) and rt.equipped(me) >= 0:
            return (0, True, 0.0, 0.0)
        return (1, False, *rt.heading(me))

    return [p0, p1, p2]


@pytest.mark.parametrize("k", range(3))
def test_copy_goes_on_exactly_as_the_original(k):
    g = Game(busy_spec(), level=busy_level())
    pol = policies()[k]
    a = g.episode(3 + k, pol)
    t = [57, 123, 301][k]
    a.run(stop=t)
    b = g.episode(3 + k, pol, state=a.state.copy())
    c = a.copy()
    sa, sb, sc = a.run(), b.run(), c.run()
    assert sa == sb == sc
    assert a.state.same_as(b.state) and a.state.same_as(c.state)
    # and the same as running straight through
    d = g.episode(3 + k, pol)
    assert d.run() == sa and d.state.same_as(a.state)


def test_initial_states_are_cached_and_copied():
    g = Game(busy_spec(), level=busy_level())
    s1 = g.initial_state(3)
    s1.x[0] += 1.0
    s2 = g.initial_state(3)
    assert s2.x[0] != s1.x[0]
    assert s2.same_as(g.initial_state(3))
    assert not g.initial_state(4).same_as(s2)


def test_copy_is_independent():
    g = Game(busy_spec(), level=busy_level())
    a = g.episode(3, policies()[0])
    a.run(stop=50)
    s = a.state.copy()
    a.run(stop=100)
    assert s.frame == 50 and a.state.frame == 100
    assert not np.array_equal(s.x[:s.n], a.state.x[:s.n])


def digest(state) -> str:
    h = hashlib.sha256()
    for k, v in state.arrays().items():
        h.update(k.encode())
        h.update(np.ascontiguousarray(v).tobytes())
    h.update(repr(state.storage[:state.n]).encode())
    h.update(state.surface.tobytes())
    return h.hexdigest()


SCRIPT = """
import sys
sys.path.insert(0, {root!r})
from beyond_grid.engine import Game
from tests.test_engine_copy import busy_spec, busy_level, policies, digest
g = Game(busy_spec(), level=busy_level())
ep = g.episode(5, policies()[1])
print(repr(ep.run()), digest(ep.state))
"""


def test_determinism_in_a_fresh_process():
    g = Game(busy_spec(), level=busy_level())
    ep = g.episode(5, policies()[1])
    here = f"{ep.run()!r} {digest(ep.state)}"
    out = subprocess.run([sys.executable, "-c", SCRIPT.format(root=str(ROOT))], capture_output=True,
                         text=True, timeout=300, cwd=str(ROOT), env={"PYTHONHASHSEED": "123", "PATH": ""})
    assert out.returncode == 0, out.stderr
    assert here in out.stdout.splitlines()


def test_draws_come_from_the_states_generator():
    # every draw, whoever makes it, is the next number of the one generator the state carries
    g = Game(busy_spec(), level=busy_level())
    ep = g.episode(9)
    sim = ep.sim
    ep.run(stop=3)
    mirror = sim.state.rng.copy()
    for me in (-1, 0, 5):
        assert sim.uniform(me, 0.0, 1.0) == mirror.uniform(0.0, 1.0)
        assert sim.coin(me) == mirror.next_bool()
        assert sim.random_direction(me) == mirror.direction()
    assert sim.state.rng == mirror


def test_episode_trace():
    g = Game(busy_spec(frames=30), level=busy_level())
    frames = []
    ep = g.episode(3, policies()[0], trace=frames.append)
    score = ep.run()
    assert [f["frame"] for f in frames] == list(range(1, 31))
    assert sum(f["reward"] for f in frames) == pytest.approx(score)
    f = frames[0]
    init = g.initial_state(3)
    ob = f["objects"][0]
    assert set(ob) >= {"id", "template", "x", "y", "dir", "alive"}
    assert (ob["x"], ob["y"]) == (init.x[0], init.y[0])          # the state the policies saw
    assert ob["template"] == "Mouse" and "action" in ob
    assert ob["action"]["move"] in ("forward", "turn", "back", "none")
    assert all("action" not in o for o in f["objects"] if o["template"] == "Cheese")
    kinds = {e["type"] for fr in frames for e in fr["events"]}
    assert "reward" in kinds
    # tracing does not change the run
    assert g.episode(3, policies()[0]).run() == score
