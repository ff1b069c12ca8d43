"""Contacts, the flight pass, holding, destroys, creation, tiles, the end."""
from __future__ import annotations

import math

import numpy as np
import pytest

from beyond_grid.engine import NONE, Game, tile_index
from dsl.types import Type
from tests.test_engine_helpers import Lv, empty, forward, game_spec, let, place, sensor, tpl

# --- contacts -------------------------------------------------------------------------------

def bouncer_game(log):
    """A moves right for 30 frames, then left, then right: it meets B twice."""
    def script(rt, me, b=()):
        f = rt.state.frame
        return (1 if f <= 30 or f > 60 else -1, False, 1.0, 0.0)

    def hit(rt, me, b=()):
        log.append((rt.state.frame, me, b[0]))

    A = tpl("A", ("sphere", 0.4), script=script, on_collision=hit)
    B = tpl("B", ("sphere", 0.4), on_collision=hit)
    return game_spec([A, B], "A", setup=[place(0, 0.0, 0.0), place(1, 1.2, 0.0)], frames=120)


def test_contacts_fire_once_on_entering_and_rearm_on_separation():
    log = []
    ep = Game(bouncer_game(log), level=empty(8, 8)).episode(3)
    ep.run()
    frames = sorted({f for f, _, _ in log})
    assert len(frames) == 2                               # two approaches, two events
    first = [e for e in log if e[0] == frames[0]]
    assert first == [(frames[0], 0, 1), (frames[0], 1, 0)]  # both sides, lower index first, #0 = other


def test_contact_is_gap_within_001():
    log = []

    def hit(rt, me, b=()):
        log.append(rt.state.frame)

    A = tpl("A", ("sphere", 0.4), on_collision=hit)
    B = tpl("B", ("sphere", 0.4))
    for gap, fires in ((0.0099, True), (0.0101, False)):
        log.clear()
        spec = game_spec([A, B], "A", setup=[place(0, 0.0, 0.0), place(1, 0.4 + gap, 0.0)], frames=3)
        Game(spec, level=empty(8, 8)).episode(3).run()
        assert bool(log) == fires


def test_held_items_are_skipped_by_contacts():
    log = []

    def grab(rt, me, b=()):
        if rt.state.frame == 1:
            rt.put_on(1, 0)
        return (1, False, 1.0, 0.0)

    def hit(rt, me, b=()):
        log.append((rt.state.frame, b[0]))

    A = tpl("A", ("sphere", 0.4), script=grab)
    Item = tpl("Item", ("sphere", 0.2), on_collision=hit, passable=True)
    C = tpl("C", ("sphere", 0.4), passable=True)
    spec = game_spec([A, Item, C], "A", setup=[place(0, 0.0, 0.0), place(1, -3.0, 0.0), place(2, 2.0, 0.0)],
                     frames=80)
    ep = Game(spec, level=empty(8, 8)).episode(3)
    ep.run()
    assert ep.state.holder[1] == 0 and ep.state.equipped[0] == 1
    assert log == []                                    # carried through C without an event
    assert ep.state.x[1] == ep.state.x[0]               # and it follows its holder


# --- throwing and the flight pass ------------------------------------------------------------

def thrower_game(throw_frame=2, frames=200):
    def script(rt, me, b=()):
        if rt.state.frame == throw_frame:
            return (0, True, 1.0, 0.0)
        return None

    def use(rt, me, b=()):
        rt.throw(me, 1.0, 0.0)

    def init(rt, me, b=()):
        p = rt.create(0)
        rt.set_position(p, -3.0, 0.0)
        rt.set_heading(p, 1.0, 0.0)
        ball = rt.create(1)
        rt.set_position(ball, -3.0, 0.0)
        rt.put_on(ball, p)

    P = tpl("P", ("capsule", 0.4, 1.6), script=script, on_use=use)
    Ball = tpl("Ball", ("sphere", 0.4), passable=True)
    return game_spec([P, Ball], "P", width=12, height=12, setup=[init], frames=frames, physics=True)


def test_thrown_ball_flies_bounces_and_stops():
    g = Game(thrower_game(), level=empty(12, 12))
    ep = g.episode(3)
    zs, xs, stuns = [], [], []
    while not ep.done:
        ep.step()
        zs.append(ep.state.z[1])
        xs.append(ep.state.x[1])
        stuns.append(ep.state.stun[0])
    # held at the holder's top less 0.1: z = 0.8 + (1.6 + 0.4)/2 - 0.1 = 1.7
    assert ep.state.holder[1] == NONE
    assert zs[0] == pytest.approx(1.7) and xs[0] == -3.0   # frame 1: lifted onto the holder
    assert stuns[1] == 15 and stuns[15] == 1 and stuns[16] == 0   # frames 3..17 skipped
    # frame 2: the throw (0.2 a frame along x), then the flight pass moves it and gravity starts
    assert xs[1] == pytest.approx(-3.0 + 0.2)
    assert zs[1] == pytest.approx(1.7 - 0.005)
    # hand-computed flight: z_k = 1.7 - 0.005 * k (k+1) / 2 until it reaches the ground (0.2)
    k_land = next(k for k in range(1, 100) if 1.7 - 0.005 * k * (k + 1) / 2 < 0.2)
    assert zs[k_land] == pytest.approx(0.2)
    assert zs[k_land - 1] > 0.2
    assert xs[k_land] == pytest.approx(-3.0 + 0.2 * k_land)
    # then it bounces lower and lower, halving its speed on every landing, and stops dead
    assert zs[-1] == pytest.approx(0.2)
    assert ep.state.vx[1] == 0.0 and ep.state.vz[1] == 0.0
    rest = xs[-1]
    assert -3.0 + 0.2 * k_land < rest < -3.0 + 0.2 * k_land + 0.2 * k_land     # less than twice the flight


def test_thrown_ball_reflects_off_the_arena_edge():
    def init(rt, me, b=()):
        p = rt.create(0)
        rt.set_position(p, 4.95, 0.0)
        rt.set_heading(p, 1.0, 0.0)
        ball = rt.create(1)
        rt.set_position(ball, 4.95, 0.0)
        rt.put_on(ball, p)

    spec = thrower_game()
    spec = game_spec(list(spec.templates), "P", width=12, height=12, setup=[init], frames=40, physics=True)
    ep = Game(spec, level=empty(12, 12)).episode(3)
    for _ in range(5):
        ep.step()                                        # lifted, then thrown at +x: 5.15 ... 5.75
    assert ep.state.x[1] == pytest.approx(5.75) and ep.state.vx[1] == pytest.approx(0.2)
    ep.step()                                            # 5.95: past the edge (6 - 0.2): clamped, reflected
    assert ep.state.x[1] == pytest.approx(5.8)
    assert ep.state.vx[1] == pytest.approx(-0.1)


def test_physics_only_runs_in_games_that_throw():
    spec = thrower_game()
    spec = game_spec(list(spec.templates), "P", width=12, height=12, setup=list(spec.setup), frames=40,
                     physics=False)
    ep = Game(spec, level=empty(12, 12)).episode(3)
    ep.run()
    assert ep.state.vx[1] == pytest.approx(0.2) and ep.state.x[1] == pytest.approx(-3.0)


# --- destroys -------------------------------------------------------------------------------

def test_destroy_clears_every_reference():
    def kill(rt, me, b=()):
        if rt.state.frame == 2:
            rt.destroy(1)
        return None

    def watch(rt, me, b=()):
        return 1 if rt.state.frame < 3 else rt.load(me, 0)

    A = tpl("A", script=kill)
    Item = tpl("Item", ("sphere", 0.2))
    W = tpl("W", sensors=(sensor("seen", watch, Type.OBJECT, 0),),
            lets=(let("kept", lambda rt, me, b=(): 1, Type.OBJECT, 1),
                  let("count", lambda rt, me, b=(): 1.0, Type.FLOAT, 2)))

    def init(rt, me, b=()):
        a = rt.create(0)
        i = rt.create(1)
        rt.create(2)
        rt.put_on(i, a)

    spec = game_spec([A, Item, W], "A", setup=[init], frames=10)
    ep = Game(spec, level=empty(8, 8)).episode(3)
    ep.step()
    assert ep.state.storage[2] == [1, 1, 1.0]
    assert ep.state.equipped[0] == 1
    ep.step()                                          # destroyed at the end of frame 2
    s = ep.state
    assert not s.alive[1] and s.storage[1] is None
    assert s.equipped[0] == NONE
    assert s.storage[2][0] == NONE and s.storage[2][1] == NONE and s.storage[2][2] == 1.0
    assert not s.contact[1].any() and not s.contact[:, 1].any()


def test_create_takes_the_lowest_free_slot_and_a_free_tile():
    made = []

    def script(rt, me, b=()):
        f = rt.state.frame
        if f == 1:
            rt.destroy(1)
        if f == 2:
            made.append(rt.create(1))
            made.append(rt.create(1))
        return None

    A = tpl("A", script=script)
    B = tpl("B", ("sphere", 0.2))
    solid = np.ones((4, 4), dtype=bool)
    solid[1, 1] = solid[2, 2] = solid[1, 2] = False
    spec = game_spec([A, B], "A", width=4, height=4,
                     setup=[place(0, -0.5, -0.5), lambda rt, me, b=(): rt.create(1),
                            lambda rt, me, b=(): rt.create(1)], frames=3)
    g = Game(spec, level=Lv(solid))
    ep = g.episode(3)
    s = ep.state
    tiles = {(math.floor(s.y[o] + 2), math.floor(s.x[o] + 2)) for o in (0, 1, 2)}
    assert tiles == {(1, 1), (2, 2), (1, 2)}           # every free tile taken once
    ep.run()
    assert made == [1, NONE]          # slot 1 again (its tile is free again), then no free tile
    # a small object is jittered inside its tile, its footprint inside the tile
    for o in (1, 2):
        fx = s.x[o] + 2 - math.floor(s.x[o] + 2)
        assert 0.1 - 1e-12 <= fx <= 0.9 + 1e-12


def test_episode_ends_when_no_player_is_left():
    def die(rt, me, b=()):
        if rt.state.frame == 5:
            rt.damage(me, 1.0, NONE)
        return None

    spec = game_spec([tpl("A", script=die)], "A", setup=[place(0, 0.0, 0.0)],
                     on_frame=lambda rt, me, b=(): rt.reward(1.0), frames=100)
    ep = Game(spec, level=empty(8, 8)).episode(3)
    assert ep.run() == 5.0 and ep.frame == 5 and ep.done


def test_episode_ends_at_the_frame_limit():
    spec = game_spec([tpl("A", script=forward)], "A", setup=[place(0, 0.0, 0.0)],
                     on_frame=lambda rt, me, b=(): rt.reward(0.5), frames=40)
    g = Game(spec, level=empty(8, 8))
    ep = g.episode(3)
    assert ep.frames_limit == 40
    assert ep.run(stop=10) == 5.0 and ep.frame == 10 and not ep.done
    assert ep.run() == 20.0 and ep.done
    assert g.play(None, 3) == 20.0
    r = g.evaluate(None, seeds=[3, 4])
    assert r == {"scores": [20.0, 20.0], "min": 20.0, "mean": 20.0}


def test_stunned_objects_skip_sensors_and_policy_but_run_on_frame():
    calls = []
    A = tpl("A", script=lambda rt, me, b=(): calls.append("policy"),
            on_frame=lambda rt, me, b=(): calls.append("frame"),
            sensors=(sensor("s", lambda rt, me, b=(): calls.append("sensor"), Type.BOOL),))

    def init(rt, me, b=()):
        o = rt.create(0)
        rt._set("stun", rt.STUN, o, 2)

    spec = game_spec([A], "A", setup=[init], frames=3)
    Game(spec, level=empty(8, 8)).episode(3).run()
    assert calls == ["frame", "frame", "frame", "sensor", "policy"]


# --- tiles -----------------------------------------------------------------------------------

def test_tiles_change_and_read():
    def paint(rt, me, b=()):
        changed = rt.change_tile(me, "E")
        rt.store(me, 0, changed)

    A = tpl("A", script=forward, on_frame=paint, lets=(let("c", lambda rt, me, b=(): False, Type.BOOL, 0),))
    spec = game_spec([A], "A", setup=[place(0, -3.5, 0.5)], frames=30)
    g = Game(spec, level=empty(8, 8))
    ep = g.episode(3)
    ep.run()
    s = ep.state
    assert "".join(s.surface[4, :]) == "EEGGGGGG"        # from x = -3.5 to -3.5 + 1.16
    assert ep.sim.surface(-3.5, 0.5) == "E" and ep.sim.surface(0.5, 0.5) == "G"
    assert ep.sim.surface(9.0, 0.0) == ""
    ep.sim.rewrite_tiles("E", "G")
    assert (s.surface == "G").all()
    assert (g.initial_state(3).surface == "G").all()     # the cached initial state is untouched


def test_tile_index_is_helper_round_of_u_minus_half():
    # Helper.Round(u) = round(u - 0.5), halves away from zero: floor(u) except at u = 0
    assert tile_index(0.0) == -1                    # the grid's low edge is outside it
    assert tile_index(2.0 ** -60) == -1             # u - 0.5 rounds to -0.5: still outside
    assert tile_index(2.0 ** -50) == 0
    assert tile_index(0.5) == 0 and tile_index(math.nextafter(1.0, 0.0)) == 0
    assert tile_index(1.0) == 1 and tile_index(7.0) == 7 and tile_index(7.999) == 7
    assert tile_index(8.0) == 8                     # the high edge: outside an 8-wide grid
    assert tile_index(-0.25) == -1 and tile_index(-1.0) == -2
    for u in np.random.default_rng(1).uniform(1e-6, 9.0, 500):
        assert tile_index(float(u)) == math.floor(u)


def test_tile_at_the_grids_low_edge_is_outside():
    surface = np.full((8, 8), "E")
    spec = game_spec([tpl("A")], "A", setup=[place(0, 0.0, 0.0)], frames=3)
    ep = Game(spec, level=Lv(np.zeros((8, 8), dtype=bool), surface)).episode(3)
    sim = ep.sim
    assert sim.surface(-4.0, 0.5) == ""             # x = -W/2: index -1
    assert sim.surface(0.5, -4.0) == ""
    assert sim.surface(-4.0 + 2.0 ** -50, 0.5) == "E"
    assert sim.surface(-3.999, -3.999) == "E"
    assert sim.surface(3.999, 3.999) == "E" and sim.surface(4.0, 0.5) == ""
    assert sim.surface(-4.5, 0.5) == ""
