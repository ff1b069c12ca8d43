"""What each construct computes (docs/dsl.md: the original's Script.cs), on
hand-built toy scenes against hand-computed values."""
import math

import numpy as np
import pytest

from dsl import PASS, Env, Type, compile_expr, parse
from dsl.compiler import OFFSETS
from dsl.toyworld import ToyRuntime
from tests.scenes import TOY_TEMPLATES

TEMPLATES = tuple(t.name for t in TOY_TEMPLATES)
MOUSE, CAT, CHEESE, ROCK = range(4)
D = math.pi / 32
NAN = float("nan")


def world(w=8, h=8, **kw):
    return ToyRuntime(w, h, TOY_TEMPLATES, **kw)


def fn(text, names=None, effects=True, binders=(), tiles=True):
    env = Env(names=names or {}, templates=TEMPLATES, binders=binders, effects=effects, tiles=tiles)
    return compile_expr(parse(text), env)


def ev(text, rt, me=0, names=None, binders=(), btypes=None, **kw):
    types = btypes if btypes is not None else tuple(Type.OBJECT for _ in binders)
    return fn(text, names, binders=types, **kw)(rt, me, tuple(binders))


def approx(v, w, tol=1e-12):
    return all(abs(a - b) <= tol for a, b in zip(v, w))


def rot(h, a):
    return (h[0] * math.cos(a) - h[1] * math.sin(a), h[0] * math.sin(a) + h[1] * math.cos(a))


class Logger(ToyRuntime):
    """Records every direction swept."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.log = []

    def sweep(self, o, ux, uy, target=-1, target_template=-1):
        self.log.append((np.atleast_1d(ux).copy(), np.atleast_1d(uy).copy()))
        return super().sweep(o, ux, uy, target, target_template)


# --- maxDirection ---------------------------------------------------------------

def test_maxdirection_order_is_the_originals():
    assert OFFSETS == [0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6, -6, 7, -7, 8, -8, 9, -9, 10, -10,
                       11, -11, 12, -12, 13, -13, 14, -14, 15, -15, 16]
    rt = Logger(8, 8, TOY_TEMPLATES)
    me = rt.add(MOUSE, 0.3, -0.2, 0.7)
    ev("(maxDirection (raydist #0))", rt, me)
    assert len(rt.log) == 1 and len(rt.log[0][0]) == 32       # one sweep call of 32 rays
    ux, uy = rt.log[0]
    for n, k in enumerate(OFFSETS):
        want = rot((math.cos(0.7), math.sin(0.7)), k * D)
        assert approx((ux[n], uy[n]), want)
    # the scalar loop (a random draw in the body) visits the same directions in order
    rt.log.clear()
    ev("(maxDirection (* (uniform 1 1) (raydist #0)))", rt, me)
    assert len(rt.log) == 32
    for n, k in enumerate(OFFSETS):
        assert approx((rt.log[n][0][0], rt.log[n][1][0]), rot((math.cos(0.7), math.sin(0.7)), k * D))


def test_maxdirection_covers_minus_84_to_plus_90_degrees():
    angles = sorted(k * D for k in OFFSETS)
    assert math.degrees(angles[0]) == pytest.approx(-84.375)
    assert math.degrees(angles[-1]) == pytest.approx(90.0)


@pytest.mark.parametrize("loop", [False, True])
def test_maxdirection_ties_go_to_the_first_tried_left_before_right(loop):
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)            # centre of a square arena, facing +x
    body = "(raydist #0)" if not loop else "(* (uniform 1 1) (raydist #0))"
    v = ev(f"(maxDirection {body})", rt, me)
    # the corners at +-45 degrees (8 steps) are equally far: +45 (left) wins
    far = (4 - 0.15) * math.sqrt(2)
    assert math.hypot(*v) == pytest.approx(far)
    assert math.atan2(v[1], v[0]) == pytest.approx(8 * D)
    # an all-equal body gives the heading itself (the first direction)
    v = ev("(maxDirection (+ 1 (* 0 (raydist #0))))", rt, me)
    assert v == (1.0, 0.0)


def test_maxdirection_scales_by_the_maximum_and_flips_for_a_negative_one():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, math.pi / 2)
    assert approx(ev("(maxDirection (+ 3 (* 0 (raydist #0))))", rt, me), (0.0, 3.0))
    assert approx(ev("(maxDirection (- (* 0 (raydist #0)) 2))", rt, me), (0.0, -2.0))


def test_maxdirection_nan_never_wins_and_nothing_beating_minus_1e6_is_zero():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    names = {"z": (0, Type.VECTOR)}
    rt.store(me, 0, (0.0, 0.0))
    assert ev("(maxDirection (alignment #0 z))", rt, me, names) == (0.0, 0.0)     # all NaN
    assert ev("(maxDirection (- (* 0 (raydist #0)) 10000000))", rt, me) == (0.0, 0.0)
    # -1e6 exactly does not beat the start
    assert ev("(maxDirection (- (* 0 (raydist #0)) 1000000))", rt, me) == (0.0, 0.0)
    # NaN in some directions: the others decide (alignment with the right-hand side)
    rt.store(me, 0, (0.0, -1.0))
    v = ev("(maxDirection (alignment #0 z))", rt, me, names)
    assert math.atan2(v[1], v[0]) == pytest.approx(-15 * D)


def test_maxdirection_batches_every_ray_of_its_body_in_one_sweep():
    rt = world()
    me = rt.add(MOUSE, 0.5, 0.5, 1.0)
    rt.add(CAT, 2.0, 1.0)
    for text, rays in [("(raydist #0)", 32), ("(gap #0)", 96), ("(rundist #0 Cat)", 32),
                       ("(* (raydist #0) (gap (left #0)))", 128),
                       ("(* (raydist (left (- #0 (dir self)))) (raydist (left (- (dir self) #0))))", 64)]:
        rt.sweeps = rt.rays = 0
        ev(f"(maxDirection {text})", rt, me)
        assert (rt.sweeps, rt.rays) == (1, rays), text


def test_maxdirection_vectorised_equals_loop():
    rt = world(surface=None)
    me = rt.add(MOUSE, 0.5, -1.0, 2.0)
    rt.add(CAT, 2.0, 1.0)
    rt.add(ROCK, -1.0, -1.5)
    for body in ["(gap #0)", "(rundist #0 Cat)", "(* (raydist #0) (alignment #0 (to 1)))",
                 "(* (raydist (left (- #0 (dir self)))) (raydist (left (- (dir self) #0))))",
                 "(raydist (* (raydist #0) #0))"]:
        text = body.replace("(to 1)", "(dir self)")
        vec = fn(f"(maxDirection {text})")
        loop = fn(f"(maxDirection (* (uniform 1 1) {text}))")
        assert "_maxdir_vec" in vec.source and "_maxdir_loop" in loop.source
        assert approx(vec(rt, me), loop(rt, me), 1e-9), body


# --- rays -------------------------------------------------------------------------

def test_raydist():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    assert ev("(raydist (dir self))", rt, me) == pytest.approx(4 - 0.15)
    assert ev("(raydist (x2 (left (dir self))))", rt, me) == pytest.approx(4 - 0.15)   # normalised
    names = {"v": (0, Type.VECTOR)}
    rt.store(me, 0, (0.0009, 0.0))        # |v|^2 < 1e-6
    assert ev("(raydist v)", rt, me, names) == -1.0
    rt.store(me, 0, (0.0011, 0.0))
    assert ev("(raydist v)", rt, me, names) == pytest.approx(3.85)
    rt.add(ROCK, 2.0, 0.0)                # blocks vision: rays stop at it
    assert ev("(raydist (dir self))", rt, me) == pytest.approx(2 - 0.4 - 0.15)
    rt.add(CAT, -1.0, 0.0)                # an ordinary object does not stop rays
    assert ev("(raydist (left (left (dir self))))", rt, me) == pytest.approx(3.85)


def test_gap_is_the_larger_jump_to_the_side_rays():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    rt.add(ROCK, 2.0, 0.62)               # its edge sits near the forward ray
    da = 2 * math.pi / 128
    d = [rt.sweep(me, *rot((1.0, 0.0), a)) for a in (0.0, -da, da)]
    want = max(abs(d[0] - d[1]), abs(d[0] - d[2]))
    assert want > 1.0
    assert ev("(gap (dir self))", rt, me) == pytest.approx(want)
    assert ev("(gap (- (dir self) (dir self)))", rt, me) == -1.0


def test_rundist_interception():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    rt.add(CAT, 2.0, 0.0)
    # toward the cat: |f - 2| = 0.35 + 0.8 f  ->  f = 1.65 / 1.8
    assert ev("(rundist (dir self) Cat)", rt, me) == pytest.approx(1.65 / 1.8)
    # away: no interception term; min(inscribed circle 3.85, raydist 3.85)
    assert ev("(rundist (left (left (dir self))) Cat)", rt, me) == pytest.approx(3.85)
    assert ev("(rundist (- (dir self) (dir self)) Cat)", rt, me) == -1.0
    # contact with any object of the template: 0
    rt.add(CAT, 0.0, -0.34)
    assert ev("(rundist (left (left (dir self))) Cat)", rt, me) == 0.0


def test_rundist_inscribed_circle_term():
    rt = world()
    # outside the circle of radius R - r = 3.85: a line missing it gives NaN
    me = rt.add(MOUSE, 3.5, 3.5, -math.pi / 4)
    assert math.isnan(ev("(rundist (dir self) Cat)", rt, me))
    assert ev("(< 0 (rundist (dir self) Cat))", rt, me) is False
    # ... and maxDirection passes over the NaN directions
    v = ev("(maxDirection (rundist #0 Cat))", rt, me)
    assert math.atan2(v[1], v[0]) != pytest.approx(-math.pi / 4)
    # a line meeting it behind gives a negative distance
    rt.objs[me].hx, rt.objs[me].hy = 1.0, 0.0
    assert ev("(rundist (dir self) Cat)", rt, me) == pytest.approx(-3.5 + math.sqrt(3.85 ** 2 - 12.25))
    # inside, the term is the distance to leave the circle
    rt.objs[me].x, rt.objs[me].y = 1.0, 0.0
    assert ev("(rundist (left (dir self)) Cat)", rt, me) == pytest.approx(math.sqrt(3.85 ** 2 - 1))


def test_rundist_equal_speeds_divides_by_zero_as_the_original():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    rt.add(CHEESE, 2.0, 0.0)              # speed 1 = the mouse's: k = 1, 0/0 = NaN, skipped
    assert ev("(rundist (dir self) Cheese)", rt, me) == pytest.approx(3.85)
    v = ev("(maxDirection (rundist #0 Cheese))", rt, me)
    loop = ev("(maxDirection (* (uniform 1 1) (rundist #0 Cheese)))", rt, me)
    assert approx(v, loop, 1e-9)


# --- objects and vectors ---------------------------------------------------------------

def test_distance_is_the_body_gap_less_001_and_w_plus_h_for_none():
    rt = world(10, 6)
    me = rt.add(MOUSE, 0.0, 0.0)
    rt.add(CAT, 3.0, 4.0)
    assert ev("(distance self (closest self Cat all))", rt, me) == pytest.approx(5 - 0.35 - 0.01)
    assert ev("(distance self none)", rt, me) == 16.0
    assert ev("(distance none none)", rt, me) == 16.0


def test_near_sees_and_visibility():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    a = rt.add(CHEESE, 0.305, 0.0)        # gap 0.005: near
    b = rt.add(CHEESE, 3.0, 0.0)
    rt.add(ROCK, 1.5, 0.0)                # between me and b
    names = {"a": (0, Type.OBJECT), "b": (1, Type.OBJECT)}
    rt.store(me, 0, a)
    rt.store(me, 1, b)
    assert ev("(near self a)", rt, me, names) is True
    assert ev("(near self b)", rt, me, names) is False
    assert ev("(near self none)", rt, me, names) is False
    assert ev("(sees self a)", rt, me, names) is True
    assert ev("(sees self b)", rt, me, names) is False      # the rock is in the way
    assert ev("(sees self none)", rt, me, names) is False
    # allVisible: only what self sees (b is hidden; a visible)
    assert ev("(closest self Cheese allVisible)", rt, me, names) == a
    rt.objs[a].x = -3.5
    assert ev("(closest self Cheese allVisible)", rt, me, names) == a
    assert ev("(closest self Cheese all)", rt, me, names) == b


def test_alignment_and_aligned():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    names = {"u": (0, Type.VECTOR), "w": (1, Type.VECTOR)}

    def both(u, w):
        rt.store(me, 0, u)
        rt.store(me, 1, w)
        return ev("(alignment u w)", rt, me, names), ev("(aligned u w)", rt, me, names)

    assert both((2.0, 0.0), (1.0, 0.0)) == (1.0, True)
    al, ad = both((1.0, 0.0), (-3.0, 0.0))
    assert al == 0.0 and ad is False
    al, ad = both((1.0, 0.0), (0.0, 5.0))
    assert al == pytest.approx(0.5 ** 0.25) and ad is False
    al, ad = both((1.0, 0.0), (1.0, 1.0))
    assert al == pytest.approx(((1 + math.sqrt(0.5)) / 2) ** 0.25) and ad is True
    al, ad = both((0.0, 0.0), (1.0, 0.0))
    assert math.isnan(al) and ad is False


def test_to_from_dir_left_right():
    rt = world()
    me = rt.add(MOUSE, 1.0, 1.0, math.pi / 2)
    cat = rt.add(CAT, 4.0, 5.0)
    held = rt.add(CHEESE, 1.0, 2.0)
    rt.objs[me].equipped, rt.objs[held].holder = held, me
    close = rt.add(CHEESE, 1.005, 1.0)
    names = {"c": (0, Type.OBJECT), "h": (1, Type.OBJECT), "k": (2, Type.OBJECT)}
    for slot, o in enumerate((cat, held, close)):
        rt.store(me, slot, o)
    assert approx(ev("(to c)", rt, me, names), (0.6, 0.8))
    assert approx(ev("(from c)", rt, me, names), (-0.6, -0.8))
    assert ev("(to none)", rt, me, names) == (0.0, 0.0)
    assert ev("(from none)", rt, me, names) == (0.0, 0.0)
    assert ev("(to h)", rt, me, names) == (0.0, 0.0)          # the held item
    assert ev("(from h)", rt, me, names) == (0.0, 0.0)
    assert ev("(to k)", rt, me, names) == (0.0, 0.0)          # closer than 0.01
    assert approx(ev("(from k)", rt, me, names), (0.0, 1.0))  # self's heading
    assert ev("(dir none)", rt, me, names) == (0.0, 0.0)
    assert approx(ev("dir", rt, me), (0.0, 1.0))
    assert approx(ev("(left (x2 (to c)))", rt, me, names), (-1.6, 1.2))
    assert approx(ev("(right (x2 (to c)))", rt, me, names), (1.6, -1.2))
    assert approx(ev("left", rt, me), (-1.0, 0.0))
    assert approx(ev("(right)", rt, me), (1.0, 0.0))
    assert ev("(equipped)", rt, me) == held
    assert ev("(holder h)", rt, me, names) == me
    assert ev("(equipped none)", rt, me) == -1


def test_closest_strict_ties_to_lowest_index_skips_held_and_uses_body_gap():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    c1 = rt.add(CAT, 2.0, 0.0)
    c2 = rt.add(CAT, -2.0, 0.0)           # the same gap: the lower index wins
    assert ev("(closest self Cat all)", rt, me) == c1
    rt.objs[c1].holder = c2               # held items are skipped
    assert ev("(closest self Cat all)", rt, me) == c2
    rt.objs[c1].holder = -1
    rock = rt.add(ROCK, 0.0, 2.1)         # centre 2.1 away, but body gap 1.55 < 1.65
    assert ev("(closest self (or (Cat #0) (Rock #0)) all)", rt, me) == rock
    assert ev("(closest none Cat all)", rt, me) == -1
    assert ev("(closest self Cheese all)", rt, me) == -1
    # the predicate's binder is the candidate; self stays the running object
    assert ev("(closest (closest self Rock all) (== #0 self) all)", rt, me) == me


def test_closest_start_is_1000():
    rt = world(3000, 10)
    me = rt.add(MOUSE, -1400.0, 0.0)
    rt.add(CAT, 1400.0, 0.0)              # body gap 2799.65 >= 1000: not found
    assert ev("(closest self Cat all)", rt, me) == -1


def test_beamcast_amount_gettemplate():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    rt.add(CHEESE, -1.0, 0.0)
    c = rt.add(CAT, 2.0, 0.1)
    rt.add(CAT, 3.0, 0.0)
    assert ev("(beamcast (dir self))", rt, me) == c
    assert ev("(beamcast (left (dir self)))", rt, me) == -1
    assert ev("(beamcast (- (dir self) (dir self)))", rt, me) == -1
    assert ev("(amount Cat)", rt, me) == 2.0
    assert ev("(Cat (beamcast dir))", rt, me) is True
    assert ev("(== Mouse (getTemplate self))", rt, me) is True
    assert ev("(Cat none)", rt, me) is False


# --- actions -------------------------------------------------------------------------

def test_go_turn_use():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    assert ev("(go (left (dir self)))", rt, me) == (1, False, -0.0, 1.0)
    assert ev("(go (- (dir self) (dir self)))", rt, me) == (0, False, 0.0, 0.0) == PASS
    assert ev("(turn (left (dir self)))", rt, me) == (0, False, -0.0, 1.0)
    assert ev("use", rt, me) == (0, True, 1.0, 0.0)


def test_goto_can_reach():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    names = {"g": (0, Type.OBJECT)}
    g = rt.add(CHEESE, 0.0, 0.5)          # inside the left turning circle (r 0.8 - 0.3)
    rt.store(me, 0, g)
    assert ev("(goto g)", rt, me, names) == (0, False, 0.0, 0.5)
    rt.objs[g].x = 2.0
    assert ev("(goto g)", rt, me, names) == (1, False, 2.0, 0.5)
    rt.objs[g].x, rt.objs[g].y = 0.0, -0.5   # the right-hand circle
    assert ev("(goto g)", rt, me, names)[0] == 0
    rock = rt.add(ROCK, 0.0, 0.5)         # radii 0.55: circle radius 0.25, 0.3 from its centre
    rt.store(me, 0, rock)
    assert ev("(goto g)", rt, me, names) == (1, False, 0.0, 0.5)
    rt.store(me, 0, -1)
    assert ev("(goto g)", rt, me, names) == PASS
    rt.store(me, 0, rt.add(CHEESE, 0.0, 0.0))  # at self's centre: turn only
    assert ev("(goto g)", rt, me, names) == (0, False, 0.0, 0.0)


def test_if_is_lazy_and_chains():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    rt.sweeps = 0
    assert ev("(if true use (go (maxDirection (raydist #0))))", rt, me) == (0, True, 1.0, 0.0)
    assert rt.sweeps == 0
    assert ev("(if false use)", rt, me) == PASS
    assert ev("(if false use false (go dir) (turn left))", rt, me) == (0, False, -0.0, 1.0)
    assert ev("(if false use true (go dir) (turn left))", rt, me) == (1, False, 1.0, 0.0)
    # a statement if: effects of the taken branch only
    ev("(if (< 1 2) (reward 1) (reward 5))", rt, me)
    assert rt.score == 1.0
    ev("(if false (reward 5))", rt, me)
    assert rt.score == 1.0


def test_comparisons_and_nan():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0, 0.0)
    nan = "(alignment (- dir dir) dir)"
    assert ev(f"(< {nan} 1)", rt, me) is False
    assert ev(f"(< 1 {nan})", rt, me) is False
    assert ev(f"(== {nan} {nan})", rt, me) is False
    assert ev("(== 2.5 constant)", rt, me) is True
    assert ev("(< 1 1)", rt, me) is False
    assert ev("(not (< 1 2))", rt, me) is False
    assert ev("(!= self none)", rt, me) is True
    assert ev("(== none none)", rt, me) is True
    assert ev("(and true (or false true) true)", rt, me) is True


def test_and_or_evaluate_both_sides():
    rt = world(surface=[["G"] * 8 for _ in range(8)])
    me = rt.add(MOUSE, 0.2, 0.2)
    assert ev('(and false (changeTileTo "E"))', rt, me) is False
    assert rt.surface(0.2, 0.2) == "E"
    assert ev('(or true (changeTileTo "A"))', rt, me) is True
    assert rt.surface(0.2, 0.2) == "A"


# --- floats -------------------------------------------------------------------------

def test_arithmetic():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    assert ev("constant", rt, me) == 2.5
    assert ev("(x2 constant)", rt, me) == 5.0
    assert ev("(square -3)", rt, me) == 9.0
    assert ev("(* 2 (+ 1 -13.8))", rt, me) == pytest.approx(-25.6)
    assert ev("(- 1e-3)", rt, me) == -0.001
    assert ev("(- 5 7)", rt, me) == -2.0
    assert ev("(dotproduct (x2 dir) left)", rt, me) == 0.0
    assert approx(ev("(* 3 dir)", rt, me), (3.0, 0.0))
    assert approx(ev("(+ dir left)", rt, me), (1.0, 1.0))


# --- tiles ------------------------------------------------------------------------------

def test_tile_looks_at_self_plus_v_unnormalised():
    surface = [["G"] * 8 for _ in range(8)]
    surface[4][7] = "E"                   # x in [3, 4], y in [0, 1]
    rt = world(surface=surface)
    me = rt.add(MOUSE, 0.5, 0.5, 0.0)
    assert ev("(tile (dir self))", rt, me) is False
    assert ev("(tile (maxDirection (raydist #0)))", rt, me) is False     # probes far along
    names = {"v": (0, Type.VECTOR)}
    rt.store(me, 0, (3.0, 0.0))
    assert ev("(tile v)", rt, me, names) is True
    rt.store(me, 0, (30.0, 0.0))          # outside the grid
    assert ev("(tile v)", rt, me, names) is False
    assert ev('(changeTileTo "E")', rt, me) is True
    assert ev('(changeTileTo "E")', rt, me) is False
    assert ev("(tile (- dir dir))", rt, me) is True
    ev('(par "E" "G")', rt, me)
    assert ev("(tile (- dir dir))", rt, me) is False


# --- statements ------------------------------------------------------------------------------

def test_seq_store_let_sugar():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    names = {"timer": (0, Type.FLOAT), "chase": (1, Type.BOOL)}
    rt.store(me, 0, 0.5)
    rt.store(me, 1, True)
    cat = "(seq (-= timer 1.0) (if (< timer 0.0) (seq (= timer 300.0) (= chase (not chase)))) (if chase use (go dir)))"
    assert ev(cat, rt, me, names) == (1, False, 1.0, 0.0)
    assert rt.load(me, 0) == 300.0 and rt.load(me, 1) is False
    assert ev(cat, rt, me, names) == (1, False, 1.0, 0.0)
    assert rt.load(me, 0) == 299.0
    ev("(+= timer 1)", rt, me, names)
    assert rt.load(me, 0) == 300.0


def test_for_foreach_create_destroy_position_damage():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    ev("(for 3 (create Cat))", rt, me)
    cats = [o for o in rt.objects() if rt.template_of(o) == CAT]
    assert len(cats) == 3
    ev("(foreach Cat (position #0 1 2))", rt, me)
    assert all(rt.pos(o) == (1.0, 2.0) for o in cats)
    ev("(foreach Cat (position #0 (+ (dir #0) (dir self))))", rt, me)
    ev("(position (create Cheese) 0.5 -0.5)", rt, me)
    assert rt.pos(len(rt.objs) - 1) == (0.5, -0.5)
    ev("(foreach Cat (foreach Cat (reward 1)))", rt, me)       # nested binders
    assert rt.score == 9.0
    ev("(foreach Cat (if (== #0 (closest self Cat all)) (destroy #0)))", rt, me)
    rt.end_frame()
    assert sum(1 for o in rt.objects() if rt.template_of(o) == CAT) == 2
    ev("(damage self 1.0 none)", rt, me)
    assert ("damage", me, 1.0, -1) in rt.events
    ev("(destroy none)", rt, me)          # nothing


def test_on_collision_binder_and_nested_levels():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    cat = rt.add(CAT, 1.0, 0.0)
    handler = "(if (Cat #0) (damage self 1.0 #0))"
    ev(handler, rt, me, binders=(cat,))
    assert ("damage", me, 1.0, cat) in rt.events
    # inside the handler, foreach binds #1
    ev("(foreach Cat (if (== #0 #1) (reward 7)))", rt, me, binders=(cat,))
    assert rt.score == 7.0
    # a predicate inside maxDirection inside foreach: levels #0 object, #1 vector, #2 object
    text = "(maxDirection (* (raydist #1) (distance self (closest self (== #2 #0) all))))"
    v = ev(text, rt, me, binders=(cat,))
    gap = 1.0 - 0.35 - 0.01
    assert math.hypot(*v) == pytest.approx((4 - 0.15) * math.sqrt(2) * gap)


def test_randomness_goes_through_the_runtime():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    x = ev("(uniform 2 3)", rt, me)
    assert 2 <= x < 3
    assert ev("coin", rt, me) in (True, False)
    v = ev("randomDirection", rt, me)
    assert math.hypot(*v) == pytest.approx(1.0)


def test_root_binder_count_must_match():
    rt = world()
    me = rt.add(MOUSE, 0.0, 0.0)
    f = fn("(reward 1)", binders=(Type.OBJECT,))
    f(rt, me, (0,))
    assert rt.score == 1.0
