"""Turning and moving: VH.Clamped, ExecuteGo / Collision.Move."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from beyond_grid import movement as mv
from beyond_grid.engine import Game
from tests.test_engine_helpers import Lv, action, empty, forward, game_spec, place, sensor, tpl

# --- turning --------------------------------------------------------------------------------

def turn(h, t, speed=1.0):
    a = 0.05 * speed
    return mv.turn_toward(h[0], h[1], t[0], t[1], math.cos(a), math.sin(a))


def test_turn_is_clamped_to_005_times_speed():
    hx, hy = turn((1.0, 0.0), (0.0, 1.0))
    assert math.isclose(math.atan2(hy, hx), 0.05, abs_tol=1e-12)
    hx, hy = turn((1.0, 0.0), (0.0, -3.0), speed=0.8)
    assert math.isclose(math.atan2(hy, hx), -0.04, abs_tol=1e-12)


def test_target_behind_turns_clockwise():
    hx, hy = turn((1.0, 0.0), (-1.0, 0.0))
    assert math.isclose(math.atan2(hy, hx), -0.05, abs_tol=1e-12)
    # det(dir, target) just below 0.0005: still clockwise, though the target is a hair to the left
    hx, hy = turn((1.0, 0.0), (-1.0, 0.0004))
    assert math.atan2(hy, hx) < 0.0
    hx, hy = turn((1.0, 0.0), (-1.0, 0.001))
    assert math.atan2(hy, hx) > 0.0


def test_turn_snaps_to_the_target_instead_of_overshooting():
    t = (math.cos(0.03), math.sin(0.03))
    hx, hy = turn((1.0, 0.0), (5 * t[0], 5 * t[1]))
    assert (hx, hy) == pytest.approx(t, abs=1e-15)
    hx, hy = turn((1.0, 0.0), (1.0, 0.0))
    assert (hx, hy) == (1.0, 0.0)


def test_turn_snaps_to_the_normalised_target_on_either_side():
    # the rotated heading has passed the target: the heading is the target, normalised
    for ang in (0.03, -0.03, 0.0):
        t = (7 * math.cos(ang), 7 * math.sin(ang))
        assert turn((1.0, 0.0), t) == mv.unit(*t)
    # not passed: the plain rotation, not renormalised (VH.Clamped does not)
    h = (0.6, 0.8000000000000002)
    c, s = math.cos(0.05), math.sin(0.05)
    assert turn(h, (-0.8, 0.6)) == (h[0] * c - h[1] * s, h[0] * s + h[1] * c)
    assert turn(h, (0.8, -0.6)) == (h[0] * c + h[1] * s, h[1] * c - h[0] * s)


def test_a_short_vector_at_a_large_angle_turns_toward_it():
    # |v| = 0.0004 at 100 degrees to the left: det(dir, v) = 0.00039 < 0.0005, but the
    # original normalises v first (det 0.98): counter-clockwise
    a = math.radians(100)
    hx, hy = turn((1.0, 0.0), (0.0004 * math.cos(a), 0.0004 * math.sin(a)))
    assert math.isclose(math.atan2(hy, hx), 0.05, abs_tol=1e-12)
    hx, hy = turn((1.0, 0.0), (1e-9 * math.cos(a), 1e-9 * math.sin(a)))
    assert math.isclose(math.atan2(hy, hx), 0.05, abs_tol=1e-12)
    # and at 100 degrees to the right: clockwise
    hx, hy = turn((1.0, 0.0), (0.0004 * math.cos(a), -0.0004 * math.sin(a)))
    assert math.isclose(math.atan2(hy, hx), -0.05, abs_tol=1e-12)


def test_a_non_finite_vector_leaves_the_heading():
    h = (0.6, 0.8)
    inf, nan = math.inf, math.nan
    # NaN components, an infinite one (normalised: NaN), and one that underflows
    # to a zero length (normalised by IEEE division: inf and NaN)
    for t in ((nan, 1.0), (1.0, nan), (inf, 0.0), (-inf, inf), (1e-200, 0.0), (0.0, -1e-170)):
        assert turn(h, t) == h, t


def test_exactly_behind_turns_clockwise_and_det_0_0005_does_not_turn():
    for t in ((-1.0, 0.0), (-1e-3, 0.0), (-1e6, 0.0)):
        hx, hy = turn((1.0, 0.0), t)
        assert math.isclose(math.atan2(hy, hx), -0.05, abs_tol=1e-12)
    # a target whose normalised det with the heading (1, 0) is exactly 0.0005: no turn
    x = -math.sqrt(1.0 - 0.0005 ** 2)
    for _ in range(64):
        u = mv.unit(x, 0.0005)
        if u[1] == 0.0005:
            break
        x = math.nextafter(x, -math.inf if u[1] > 0.0005 else 0.0)
    assert mv.unit(x, 0.0005)[1] == 0.0005
    assert turn((1.0, 0.0), (x, 0.0005)) == (1.0, 0.0)
    assert turn((1.0, 0.0), (-x, 0.0005)) == (1.0, 0.0)          # ahead-left as well
    # a hair either side of it: clockwise below, counter-clockwise above
    assert turn((1.0, 0.0), (x, 0.00049))[1] < 0.0
    assert turn((1.0, 0.0), (x, 0.00051))[1] > 0.0


def test_heading_stays_unit_after_many_turns():
    h = (1.0, 0.0)
    for k in range(5000):
        h = turn(h, (math.cos(k), math.sin(k * 1.3)))
    assert math.isclose(math.hypot(*h), 1.0, abs_tol=1e-12)


# --- one object in an open arena ---------------------------------------------------------------

def one_mover(script, speed=1.0, x=0.0, y=0.0, hx=1.0, hy=0.0, level=None, shape=("sphere", 0.3)):
    spec = game_spec([tpl("A", shape, speed=speed, script=script)], "A", width=8, height=8,
                     setup=[place(0, x, y, hx, hy)])
    return Game(spec, level=level or empty(8, 8)).episode(3)


def test_forward_moves_004_times_speed_along_the_new_heading():
    ep = one_mover(forward, speed=0.8)
    ep.step()
    assert ep.state.x[0] == pytest.approx(0.032, abs=1e-15) and ep.state.y[0] == 0.0
    ep = one_mover(action(1, 0.0, 1.0))        # turn 0.05 toward +y, then move along the new heading
    ep.step()
    assert (ep.state.x[0], ep.state.y[0]) == pytest.approx((0.04 * math.cos(0.05), 0.04 * math.sin(0.05)))


def test_back_moves_against_the_heading_and_turn_does_not_move():
    ep = one_mover(action(-1, 1.0, 0.0))
    ep.step()
    assert ep.state.x[0] == pytest.approx(-0.04)
    ep = one_mover(action(0, 0.0, 1.0))
    ep.step()
    assert (ep.state.x[0], ep.state.y[0]) == (0.0, 0.0)
    assert math.atan2(ep.state.hy[0], ep.state.hx[0]) == pytest.approx(0.05)


def test_zero_vector_keeps_the_heading():
    ep = one_mover(action(1, 0.0, 0.0), hx=0.0, hy=1.0)
    ep.step()
    assert (ep.state.x[0], ep.state.y[0]) == pytest.approx((0.0, 0.04))
    assert (ep.state.hx[0], ep.state.hy[0]) == (0.0, 1.0)


def test_a_nan_vector_keeps_the_heading_and_still_moves():
    ep = one_mover(action(1, math.nan, 1.0), hx=0.0, hy=1.0)
    ep.step()
    assert (ep.state.hx[0], ep.state.hy[0]) == (0.0, 1.0)
    assert (ep.state.x[0], ep.state.y[0]) == pytest.approx((0.0, 0.04))


def test_slides_along_the_arena_wall():
    # radius 0.15, the wall at x = 4: the centre stops at 4 - 0.15 (minus the 1e-3 push-off)
    d = (1.0, 1.0)
    ep = one_mover(action(1, *d), x=3.8, y=0.0, hx=d[0] / math.sqrt(2), hy=d[1] / math.sqrt(2))
    ys = []
    for _ in range(20):
        ep.step()
        ys.append(ep.state.y[0])
    x = ep.state.x[0]
    assert x <= 4.0 - 0.15 + 1e-12 and x > 4.0 - 0.15 - 2e-3
    steps = np.diff(ys)
    # once against the wall, the motion left is the tangential component: 0.04 * sin(45 deg)
    assert steps[-1] == pytest.approx(0.04 / math.sqrt(2), rel=1e-9)


def test_slides_along_a_solid_tile_and_never_enters_it():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 5] = True                     # the tile x in [1, 2], y in [0, 1]
    r = 0.15
    a = math.radians(30)
    ep = one_mover(action(1, math.cos(a), math.sin(a)), x=0.4, y=0.2, hx=math.cos(a), hy=math.sin(a),
                   level=Lv(solid))
    xs, ys = [], []
    for _ in range(40):
        ep.step()
        xs.append(ep.state.x[0])
        ys.append(ep.state.y[0])
        # outside the tile's box grown by r (the original's square inflation)
        inside = (1.0 - r < xs[-1] < 2.0 + r) and (0.0 - r < ys[-1] < 1.0 + r)
        assert not inside
    assert xs[-1] == pytest.approx(1.0 - r - 1e-3, abs=1e-9)        # stopped against the left face
    assert ys[-1] > 0.8                                             # sliding up the face


def test_stops_against_another_object():
    spec = game_spec([tpl("A", ("sphere", 0.4), script=forward), tpl("B", ("sphere", 0.6))], "A",
                     setup=[place(0, 0.0, 0.0), place(1, 1.0, 0.0)])
    ep = Game(spec, level=empty(8, 8)).episode(3)
    for _ in range(30):
        ep.step()
        gap = (ep.state.x[1] - ep.state.x[0]) - 0.2 - 0.3
        assert gap >= -1e-12
    assert gap == pytest.approx(1e-3, abs=1e-9)


def test_passable_objects_and_held_items_do_not_block():
    spec = game_spec([tpl("A", ("sphere", 0.4), script=forward),
                      tpl("Ghost", ("sphere", 0.6), passable=True)], "A",
                     setup=[place(0, 0.0, 0.0), place(1, 1.0, 0.0)])
    ep = Game(spec, level=empty(8, 8)).episode(3)
    for _ in range(50):
        ep.step()
    assert ep.state.x[0] == pytest.approx(2.0)


def test_rounded_rectangle_corner():
    # a cuboid 2 x 2: corner radius 0.2; a mover aimed at the corner diagonally is
    # stopped by the rounded corner (later than a square corner would stop it)
    r = 0.25
    h = mv.sweep_circle_rounded_rect(-2.0, -2.0, 2.0, 2.0, r, 0.0, 0.0, 1.0, 1.0)
    assert h is not None
    t, nx, ny = h
    cx = -2.0 + 2.0 * t
    # the corner circle's centre is (-0.8, -0.8), radius 0.2 + r
    assert math.hypot(cx + 0.8, cx + 0.8) == pytest.approx(0.2 + r, abs=1e-12)
    assert (nx, ny) == pytest.approx((-1 / math.sqrt(2), -1 / math.sqrt(2)))
    # a head-on approach of the flat face stops at the face + r
    t, nx, ny = mv.sweep_circle_rounded_rect(-2.0, 0.3, 2.0, 0.0, r, 0.0, 0.0, 1.0, 1.0)
    assert -2.0 + 2.0 * t == pytest.approx(-1.0 - r)
    assert (nx, ny) == (-1.0, 0.0)


def test_objects_move_in_index_order_and_see_earlier_moves():
    """Object 1's sensor reads object 0's position after 0 moved this frame;
    object 0's sensor reads object 1's position from before its move."""
    seen = {}

    def watch(rt, me, b=()):
        other = 1 - me
        seen.setdefault(me, []).append(rt.pos(other)[0])
        return other

    spec = game_spec([tpl("A", script=forward, sensors=(sensor("o", watch),))], "A",
                     setup=[place(0, 0.0, 0.0), place(0, 0.0, 2.0)])
    ep = Game(spec, level=empty(8, 8)).episode(3)
    ep.step()
    ep.step()
    assert seen[1] == pytest.approx([0.04, 0.08])      # 0 has already moved this frame
    assert seen[0] == pytest.approx([0.0, 0.04])       # 1 has not


# --- conservative advancement never penetrates ------------------------------------------------

@settings(max_examples=300, deadline=None)
@given(px=st.floats(-3, 3), py=st.floats(-3, 3), ang=st.floats(0, 2 * math.pi),
       ox=st.floats(-1, 1), oy=st.floats(-1, 1), box=st.booleans(),
       a=st.floats(0.1, 0.8), b=st.floats(0.1, 0.8), r=st.floats(0.1, 0.4), L=st.floats(0.001, 0.2))
def test_move_never_enters_an_obstacle(px, py, ang, ox, oy, box, a, b, r, L):
    obstacle = (box, ox, oy, a, b)
    if box:
        start_gap = mv.body_gap(px, py, False, r, r, r, ox, oy, True, a, b, 0.0)
    else:
        start_gap = math.hypot(px - ox, py - oy) - r - a
    if start_gap < 1e-6:
        return                                  # starts overlapping: pushed out, tested elsewhere
    dx, dy = L * math.cos(ang), L * math.sin(ang)
    nx, ny = mv.move(px, py, dx, dy, r, 4.0, 4.0, [obstacle])
    if box:
        # the rounded rectangle (corner 0.2 * min half size) grown by r
        cr = 0.2 * min(a, b)
        qx = min(max(nx, ox - a + cr), ox + a - cr)
        qy = min(max(ny, oy - b + cr), oy + b - cr)
        dist = math.hypot(nx - qx, ny - qy) - cr
    else:
        dist = math.hypot(nx - ox, ny - oy) - a
    assert dist >= r - 1e-9
    assert -4.0 + r - 1e-12 <= nx <= 4.0 - r + 1e-12 and -4.0 + r - 1e-12 <= ny <= 4.0 - r + 1e-12


def test_overlapping_movers_are_pushed_apart_slowly():
    # the original: a mover that starts inside another gets t = 0 hits: pushed 1e-3 away per
    # step; moving into it, the motion left is removed at once (one push)
    nx, ny = mv.move(0.0, 0.0, 0.04, 0.0, 0.3, 4.0, 4.0, [(False, 0.2, 0.0, 0.3, 0.0)])
    assert nx == pytest.approx(-1e-3) and ny == 0.0
    # moving away, the motion is never applied: 8 pushes of 1e-3 a frame
    nx, ny = mv.move(0.0, 0.0, -0.04, 0.0, 0.3, 4.0, 4.0, [(False, 0.2, 0.0, 0.3, 0.0)])
    assert nx == pytest.approx(-8e-3) and ny == 0.0
