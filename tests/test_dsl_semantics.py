"""What each construct computes (docs/dsl.md), its edge cases, and the
compiler checked against a direct interpreter on random programs."""
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from dsl import Signature, compile_program
from dsl.compiler import direction_offsets
from dsl.grammar import ALIGNED_DEGREES, DIRECTIONS, FAR
from dsl.syntax import parse, to_text
from dsl.toyworld import Circle, ToyPerception, ToyWorld
from tests.oracle import evaluate
from tests.scenes import random_bodies
from tests.programs import programs

SIG = Signature.from_strings({"goal": "object", "cat": "object", "gone": "object",
                              "empty": "bool", "power": "float", "wind": "vector"},
                             templates=["cattle", "cheese"], features=["tiles", "equipment"])
ME, GOAL, CAT, BALL = 0, 1, 2, 3


def world(**over):
    w = ToyWorld(circles={
        ME: Circle(0.0, 0.0, 0.5, facing=(1.0, 0.0), holds=over.pop("holds", None)),
        GOAL: Circle(3.0, 4.0, 0.5, facing=(0.0, 1.0), template=1),
        CAT: Circle(-6.0, 0.0, 0.5, facing=(-1.0, 0.0), template=0),
        BALL: Circle(0.0, -8.0, 0.3, template=1),
    }, boxes=[(9.0, -20.0, 10.0, 20.0)], ray_range=30.0)
    for k, v in over.items():
        setattr(w, k, v)
    return w


def perceive(w, **sensors):
    values = {"goal": GOAL, "cat": CAT, "gone": None, "empty": True, "power": 1.0, "wind": (0.0, 0.0)}
    values.update(sensors)
    return ToyPerception(w, ME, values)


def act(text, w=None, **sensors):
    P = perceive(w or world(), **sensors)
    return compile_program(text, SIG)(P)


def direction(text, **kw):
    tx, ty, *_ = act(f"(go {text})", **kw)
    return round(tx, 9), round(ty, 9)


def scalar(text, w=None, **kw):
    """A non-action expression's value, by the direct reading of the docs
    (tests/oracle.py) in world `w` (default: the standard one); the compiler
    is held to the same reading by the random comparison at the end."""
    return evaluate(parse(text), perceive(w or world(), **kw), SIG)


# --- actions -----------------------------------------------------------------

def test_go_presses_forward_towards_the_vector():
    assert act("(go (to goal))") == pytest.approx((0.6, 0.8, True, False))


def test_goto_turns_in_place_until_roughly_facing():
    tx, ty, fwd, use = act("(goto goal)")          # 53 degrees off: turn in place
    assert (round(tx, 9), round(ty, 9), fwd, use) == (0.6, 0.8, False, False)
    w = world()
    w.circles[GOAL].x, w.circles[GOAL].y = 5.0, 1.0  # 11 degrees off: move
    assert act("(goto goal)", w)[2] is True


def test_goto_tolerance_is_the_aligned_tolerance():
    for deg, moves in [(ALIGNED_DEGREES - 0.5, True), (ALIGNED_DEGREES + 0.5, False)]:
        w = world()
        a = math.radians(deg)
        w.circles[GOAL].x, w.circles[GOAL].y = 5 * math.cos(a), 5 * math.sin(a)
        assert act("(goto goal)", w)[2] is moves


def test_goto_none_stands_still_and_use_coasts():
    assert act("(goto gone)") == (1.0, 0.0, False, False)
    assert act("use") == (1.0, 0.0, True, True)


def test_if_picks_branch():
    assert act("(if empty use (goto gone))")[3] is True
    assert act("(if empty use (goto gone))", empty=False)[3] is False


# --- vectors -----------------------------------------------------------------

def test_to_from_left_right_minus():
    assert direction("(to goal)") == (0.6, 0.8)
    assert direction("(from goal)") == (-0.6, -0.8)
    assert direction("(left (to goal))") == (-0.8, 0.6)
    assert direction("(right (to goal))") == (0.8, -0.6)
    assert direction("(- (to goal) (to cat))") == pytest.approx((9 / math.hypot(9, 4), 4 / math.hypot(9, 4)))


def test_dir_is_the_objects_facing():
    assert direction("(dir goal)") == (0.0, 1.0)
    assert direction("(dir self)") == (1.0, 0.0)


def test_zero_vector_stands_for_the_facing():
    # (to self), (to none), (dir none) and a - a are zero vectors
    for zero in ["(to self)", "(to gone)", "(dir gone)", "(- (to goal) (to goal))", "wind"]:
        assert direction(zero) == (1.0, 0.0), zero
    assert scalar("(alignment (to gone) (to goal))") == pytest.approx(0.6)


def test_vector_sensor():
    assert direction("wind", wind=(0.0, -2.0)) == (0.0, -1.0)


# --- floats and booleans -----------------------------------------------------

def test_distance_and_none():
    assert scalar("(distance self goal)") == pytest.approx(5.0)
    assert scalar("(distance goal cat)") == pytest.approx(math.hypot(9, 4))
    assert scalar("(distance self gone)") == FAR
    assert scalar("(distance gone gone)") == FAR


def test_alignment_is_cosine():
    assert scalar("(alignment (to goal) (dir self))") == pytest.approx(0.6)
    assert scalar("(alignment (to goal) (from goal))") == pytest.approx(-1.0)
    assert scalar("(alignment (to goal) (left (to goal)))") == pytest.approx(0.0)


def test_constants_and_arithmetic():
    assert scalar("(x2 2.5)") == 5.0
    assert scalar("(* 2.5 (x2 power))", power=3.0) == 15.0


def test_comparisons():
    assert act("(if (< 2.5 (distance self goal)) use (goto gone))")[3]
    assert not act("(if (< (distance self goal) 2.5) use (goto gone))")[3]
    assert act("(if (== gone gone) use (goto gone))")[3]
    assert not act("(if (== self goal) use (goto gone))")[3]
    assert act("(if (not (== self goal)) use (goto gone))")[3]


def test_aligned_tolerance():
    w = world()
    for deg, ok in [(ALIGNED_DEGREES - 0.5, True), (ALIGNED_DEGREES + 0.5, False)]:
        a = math.radians(deg)
        w.circles[GOAL].x, w.circles[GOAL].y = 5 * math.cos(a), 5 * math.sin(a)
        assert act("(if (aligned (to goal) (dir self)) use (goto gone))", w)[3] is ok


def test_tile_reads_the_point_at_self_plus_vector():
    w = world(tiles={(3, 4), (1, 0)})
    assert act("(if (tile (to goal)) use (goto gone))", w)[3]          # point (3, 4)
    assert act("(if (tile (dir self)) use (goto gone))", w)[3]         # point (1, 0)
    assert not act("(if (tile (from goal)) use (goto gone))", w)[3]    # point (-3, -4)
    assert not act("(if (tile (to self)) use (goto gone))", w)[3]      # own tile (0, 0) is not set


def test_equipped():
    assert act("(goto (equipped self))", world(holds=GOAL))[1] == pytest.approx(0.8)
    assert act("(goto (equipped self))")[2] is False   # holds nothing: (goto none)
    assert act("(goto (equipped gone))")[2] is False


# --- rays --------------------------------------------------------------------

def test_raydist_hits_first_surface_and_caps_at_range():
    assert scalar("(raydist (dir self))") == pytest.approx(9.0)          # the wall at x = 9
    assert scalar("(raydist (from goal))") == pytest.approx(30.0)        # nothing: the ray range
    assert scalar("(raydist (to goal))") == pytest.approx(4.5)           # goal's surface
    assert scalar("(raydist (to cat))") == pytest.approx(5.5)


def test_rundist_sees_only_a_first_hit_of_its_template():
    assert scalar("(rundist (to cat) cattle)") == pytest.approx(5.5)
    assert scalar("(rundist (to cat) cheese)") == 30.0
    assert scalar("(rundist (dir self) cheese)") == 30.0                 # wall first
    w = world()
    w.circles[CAT].x = 5.0                                               # cat hides the wall
    assert scalar("(rundist (dir self) cattle)", w) == pytest.approx(4.5)


def test_gap_is_body_wide_clearance():
    w = world()
    w.circles[CAT].x, w.circles[CAT].y = 5.0, 0.8    # beside the centre line, inside body width
    assert scalar("(raydist (dir self))", w) == pytest.approx(9.0)
    assert scalar("(gap (dir self))", w) < 9.0


def test_maxdirection_samples_relative_to_facing_with_tie_break():
    offs = direction_offsets()
    assert len(offs) == DIRECTIONS and offs[0] == 0.0
    assert offs[1] > 0 > offs[2] and abs(offs[1]) == abs(offs[2])
    assert sorted(np.round(np.mod(offs, 2 * math.pi), 9)) == sorted(
        np.round(np.arange(DIRECTIONS) * 2 * math.pi / DIRECTIONS, 9))
    # a constant body: every direction ties, the facing wins
    assert direction("(maxDirection 2.5)") == (1.0, 0.0)
    # all directions but the wall's tie at the ray range: the smallest turn, left first
    w = world()
    w.circles = {ME: w.circles[ME]}
    w.boxes = [(5.0, -1.0, 6.0, 1.0)]
    tx, ty, *_ = act("(go (maxDirection (raydist #0)))", w)
    step = 2 * math.pi / DIRECTIONS
    assert (tx, ty) == pytest.approx((math.cos(step), math.sin(step)))


def test_maxdirection_alignment_finds_nearest_sample():
    tx, ty, *_ = act("(go (maxDirection (alignment #0 (to goal))))")
    best = max(range(DIRECTIONS), key=lambda k: math.cos(k * 2 * math.pi / DIRECTIONS - math.atan2(4, 3)))
    assert math.atan2(ty, tx) % (2 * math.pi) == pytest.approx(best * 2 * math.pi / DIRECTIONS)


# --- batching and sharing ----------------------------------------------------

PATHFINDING = ("(if (< (distance self goal) (raydist (to goal))) (goto goal) "
               "(go (maxDirection (* (raydist #0) (* (alignment #0 (to goal)) "
               "(alignment #0 (- (right (to goal)) (from goal))))))))")


def test_pathfinding_policy_is_one_batched_ray_query():
    policy = compile_program(PATHFINDING, SIG)
    w = world()
    w.boxes.append((1.0, 1.0, 2.0, 2.0))   # hides the goal: the sweep branch
    P = perceive(w)
    policy(P)                              # first frame: guard ray, then the sweep
    assert (P.cast_calls, P.rays_cast) == (2, DIRECTIONS + 1)
    P = perceive(w)
    policy(P)                              # the sweep of last frame's branch goes with the guard
    assert (P.cast_calls, P.rays_cast) == (1, DIRECTIONS + 1)
    w = world()
    w.circles[GOAL].solid = False          # a marker rays pass through: the goal is in sight
    P = perceive(w)                        # the guessed sweep is cast, unused, once
    policy(P)
    assert P.cast_calls == 1
    P = perceive(w)                        # ... and no longer guessed
    policy(P)
    assert (P.cast_calls, P.rays_cast) == (1, 1)


def test_identical_subexpressions_are_computed_once():
    P = perceive(world())
    compile_program("(go (maxDirection (* (raydist #0) (x2 (raydist #0)))))", SIG)(P)
    assert P.rays_cast == DIRECTIONS
    # two lambdas over the same directions share their rays too
    P = perceive(world())
    compile_program("(go (maxDirection (* (raydist #0) (alignment #0 (maxDirection (raydist #0))))))", SIG)(P)
    assert (P.cast_calls, P.rays_cast) == (1, DIRECTIONS)
    src = compile_program("(if (< (distance self goal) 2.5) (go (to goal)) (goto goal))", SIG).source
    assert src.count("P.obj('goal')") == 1


def test_single_rays_below_a_ray_guard_join_its_round():
    P = perceive(world())
    compile_program("(if (< (raydist (dir self)) 2.5) (go (maxDirection (raydist #0))) "
                    "(if (< (gap (to goal)) (raydist (to cat))) use (goto goal)))", SIG)(P)
    assert (P.cast_calls, P.rays_cast) == (1, 1 + 3 + 1)


def test_rays_that_depend_on_rays_take_another_round():
    P = perceive(world())
    compile_program("(if (< (raydist (maxDirection (raydist #0))) 2.5) use (go (to goal)))", SIG)(P)
    assert (P.cast_calls, P.rays_cast) == (2, DIRECTIONS + 1)


def test_guards_without_rays_are_decided_before_casting():
    P = perceive(world(), empty=True)
    compile_program("(if empty (goto goal) (go (maxDirection (raydist #0))))", SIG)(P)
    assert P.cast_calls == 0
    P = perceive(world(), empty=False)
    compile_program("(if empty (goto goal) (go (maxDirection (raydist #0))))", SIG)(P)
    assert (P.cast_calls, P.rays_cast) == (1, DIRECTIONS)


@settings(max_examples=150, deadline=None)
@given(programs(SIG, depth=5), st.integers(0, 10_000))
def test_batched_form_equals_direct_form(node, seed):
    from dsl.perception import decide
    policy, twin = compile_program(node, SIG), compile_program(node, SIG)  # own ray hints each
    w, sensors = random_world(seed)
    if policy.rounds is None:
        return
    P1, P2 = ToyPerception(w, 0, sensors), ToyPerception(w, 0, sensors)
    assert policy(P1) == decide(twin.rounds, P2)
    assert (P1.cast_calls, P1.rays_cast) == (P2.cast_calls, P2.rays_cast)


def test_program_without_rays_is_a_plain_function():
    assert not compile_program("(goto goal)", SIG).staged
    assert compile_program("(go (maxDirection (gap #0)))", SIG).staged


# --- the compiler agrees with the direct reading of the docs -------------------

def random_world(seed):
    rng = np.random.default_rng(seed)
    circles, boxes = random_bodies(rng, templates=2)
    tiles = {(int(i), int(j)) for i, j in rng.integers(-10, 10, (60, 2))}
    sensors = {"goal": 1, "cat": 2 if rng.random() < 0.7 else None, "gone": None,
               "empty": bool(rng.random() < 0.5), "power": float(rng.uniform(0, 5)),
               "wind": (float(rng.normal()), float(rng.normal()))}
    return ToyWorld(circles, boxes, tiles, ray_range=20.0), sensors


@settings(max_examples=400, deadline=None)
@given(programs(SIG, depth=5), st.integers(0, 10_000))
# found by hypothesis: the chosen direction is the facing's neighbour, exactly 22.5 degrees off,
# where compiler and oracle used to round the cosine to different sides of the threshold
@example(parse("(if (aligned (dir self) (maxDirection (gap (- wind #0)))) use (go wind))"), 0)
def test_compiled_equals_direct_interpretation(node, seed):
    w, sensors = random_world(seed)
    P1 = ToyPerception(w, 0, sensors)
    P2 = ToyPerception(w, 0, sensors)
    got = compile_program(node, SIG)(P1)
    want = evaluate(node, P2, SIG)
    assert got[2:] == want[2:], to_text(node)
    assert got[:2] == pytest.approx(want[:2], abs=1e-9), to_text(node)
    assert P1.cast_calls <= max(P2.cast_calls, 1)
