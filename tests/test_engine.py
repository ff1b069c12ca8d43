"""The engine: movement model, physics, events, batched rays, pools, and
determinism."""
import math
import subprocess
import sys

import pytest

from beyond_grid._pybullet import pb
from beyond_grid.game import Game, turn_toward
from beyond_grid.registry import load_game_spec
from beyond_grid.spec import parse_spec
from beyond_grid.world import DT

OPEN = """
name: Open
frames: 600
seeds: 3
arena: {size: [20, 20]}
objects:
  - name: bot
    shape: cylinder
    radius: 0.5
    spawn: {at: [-5, 0], facing: [1, 0]}
    character:
      speed: 3
      turn_rate: 90
      controller: policy
      sensors: {ball: {nearest: ball, free: true}, post: {nearest: post}, empty: {empty: true}}
  - name: ball
    shape: sphere
    radius: 0.25
    mass: 0.5
    damping: 0.3
    spawn: {at: [0, 0]}
  - name: post
    shape: cylinder
    radius: 0.5
    body: static
    spawn: {at: [6, 0]}
  - name: coin
    shape: cylinder
    radius: 0.3
    height: 0.3
    body: ghost
    rays: true
    count: 0
    pool: 3
events:
  - on: use
    near: {object: ball, within: 0.6}
    if: [{holding: {what: nothing}}]
    do: [pickup]
  - on: use
    if: [{holding: {what: ball}}]
    do: [{throw: {speed: 10}}]
  - on: contact
    between: [ball, post]
    if: [{speed_above: {of: a, value: 2}}]
    do: [{reward: 5}, {spawn: coin}]
  - on: contact
    between: [bot, coin]
    do: [{reward: 1}, {despawn: b}]
reference: "(if empty (if (< (distance self ball) 2.5) use (goto ball)) (if (aligned (dir self) (to post)) use (goto post)))"
trivial: "(goto post)"
"""


@pytest.fixture(scope="module")
def open_game():
    return Game(parse_spec(OPEN, "open.yaml"))


def test_turn_toward_takes_the_shorter_arc_at_the_turn_rate():
    step = math.radians(90) * DT
    fx, fy = turn_toward(1.0, 0.0, 0.0, 1.0, step)         # target to the left: turn counter-clockwise
    assert math.atan2(fy, fx) == pytest.approx(step)
    fx, fy = turn_toward(1.0, 0.0, 0.0, -1.0, step)        # to the right: clockwise
    assert math.atan2(fy, fx) == pytest.approx(-step)
    fx, fy = turn_toward(1.0, 0.0, -1.0, 0.0, step)        # exactly behind: counter-clockwise
    assert math.atan2(fy, fx) == pytest.approx(step)
    assert turn_toward(1.0, 0.0, 3.0, 0.0001, step) == pytest.approx((1.0, 0.0000333), abs=1e-6)


def test_forward_moves_at_fixed_speed_along_the_facing(open_game):
    ep = open_game.episode(1, "(go (dir self))")
    bot = ep.by_kind["bot"][0]
    x0 = bot.pos[0]
    for _ in range(60):
        ep.step()
    assert bot.pos[0] - x0 == pytest.approx(3.0, abs=0.05)
    assert bot.pos[1] == pytest.approx(0.0, abs=1e-6)


def test_turning_in_place_does_not_move(open_game):
    ep = open_game.episode(1, "(goto post)")            # post straight ahead: moves
    ep2 = open_game.episode(1, "(if (== self self) (goto (equipped self)) use)")  # goto none: stand still
    for _ in range(30):
        ep.step()
        ep2.step()
    assert ep.by_kind["bot"][0].pos[0] > -4.5
    assert ep2.by_kind["bot"][0].pos == pytest.approx((-5.0, 0.0), abs=1e-6)


def test_walls_stop_characters(open_game):
    ep = open_game.episode(1, "(go (from post))")         # drive into the west wall
    bot = ep.by_kind["bot"][0]
    for _ in range(300):
        ep.step()
    assert bot.pos[0] == pytest.approx(-10 + 0.5, abs=0.05)


def test_pickup_throw_hit_and_spawn(open_game):
    ep = open_game.episode(1, open_game.spec.reference)
    kinds = []
    ep.trace = lambda e, events: kinds.extend(ev[0] for ev in events)
    ep.run()
    assert "pickup" in kinds and "throw" in kinds and "spawn" in kinds
    assert ep.score >= 5


def test_held_objects_leave_physics_and_follow_the_holder(open_game):
    ep = open_game.episode(1, "(if empty (if (< (distance self ball) 2.5) use (goto ball)) (go (right (dir self))))")
    ball = ep.by_kind["ball"][0]
    bot = ep.by_kind["bot"][0]
    while ball.held_by is None and ep.frame < 400:
        ep.step()
    assert ball.held_by == bot.idx and bot.holding == ball.idx
    for _ in range(20):
        ep.step()
    assert ball.pos == bot.pos
    # parked: no collisions, invisible to rays
    frac, ids = ep.world.cast([(bot.pos[0], bot.pos[1], 0.25)], [(bot.pos[0] + 5, bot.pos[1], 0.25)])
    assert ids[0] != ball.body


def test_no_bodies_are_created_during_a_rollout(open_game):
    ep = open_game.episode(1, open_game.spec.reference)
    before = pb.getNumBodies(physicsClientId=ep.world.cid)
    ep.run()
    assert pb.getNumBodies(physicsClientId=ep.world.cid) == before


def test_contact_fires_once_per_touch_and_cooldown_holds():
    spec = load_game_spec("chase")
    game = Game(spec)
    ep = game.episode(1, spec.reference)
    times = []
    ep.trace = lambda e, events: times.extend(e.frame for ev in events if ev[0] == "reward")
    ep.run()
    assert len(times) == ep.score > 0
    assert all(b - a >= 30 for a, b in zip(times, times[1:]))


def test_rays_of_all_characters_share_one_batch_per_frame():
    """Chase: the robot's policy casts a sweep and the wandering target its
    look-ahead ray: one rayTestBatch call per frame for both."""
    game = Game(load_game_spec("chase"))
    ep = game.episode(1, "(go (maxDirection (* (raydist #0) (alignment #0 (to target)))))")
    before = dict(game.stats)
    for _ in range(100):
        ep.step()
    assert game.stats["ray_calls"] - before["ray_calls"] == 100
    assert game.stats["rays"] - before["rays"] == 100 * (16 + 1)


def test_same_program_game_seed_same_score_in_any_order():
    game = Game(load_game_spec("buttoncheese"))
    ref, triv = game.spec.reference, game.spec.trivial
    first = [game.play(ref, s) for s in (1, 2, 3)]
    mixed = [game.play(triv, 3), game.play(ref, 3), game.play(ref, 1), game.play(triv, 1), game.play(ref, 2)]
    assert [mixed[2], mixed[4], mixed[1]] == first
    fresh = Game(load_game_spec("buttoncheese"))
    assert [fresh.play(ref, s) for s in (3, 2, 1)] == first[::-1]


def test_same_score_in_a_fresh_process():
    game = Game(load_game_spec("pathfinding"))
    here = game.play(game.spec.reference, 2)
    code = ("from beyond_grid.game import Game; from beyond_grid.registry import load_game_spec;"
            "g = Game(load_game_spec('pathfinding')); print(g.play(g.spec.reference, 2))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout.strip()) == here


def test_world_cache_is_bounded():
    from beyond_grid import game as game_mod
    g = Game(load_game_spec("chase"))
    for s in range(1, g.world_cache + 4):
        g.world(s)
    assert len(g._worlds) == g.world_cache >= max(game_mod.WORLD_CACHE, g.spec.seeds)
    g.close()


def test_closed_worlds_never_disconnect_a_reused_client():
    import gc
    g = Game(load_game_spec("chase"))
    old = g.world(1)
    g.close()                       # old's client id is free again...
    fresh = Game(load_game_spec("chase"))
    ep = fresh.episode(1, "(goto target)")
    del old
    gc.collect()                    # ...and collecting old must not cut off the new client
    for _ in range(5):
        ep.step()


FREEZERS = [("Pathfinding", "(go (dir self))"), ("Lawnmower", "(go (dir self))"),
            ("Pathfinding", "(if (< (raydist (dir self)) 2.5) (go (left (dir self))) (goto goal))"),
            ("Vacuum", "(if (tile (dir self)) (go (dir self)) (go (left (dir self))))"),
            ("ButtonCheese", "(if (< (distance self button) 2.5) use (goto button))"),
            ("Chase", "(go (dir self))")]


@pytest.mark.parametrize("name, program", FREEZERS)
def test_stopping_a_frozen_world_never_changes_the_score(name, program):
    game = Game(load_game_spec(name))
    policy = game.compile(program)
    for seed in (1, 2, 3):
        full = game.episode(seed, policy)
        full.run()
        fast = game.episode(seed, policy)
        fast.stop_frozen = True
        fast.run()
        assert fast.score == full.score, (name, program, seed)
        assert fast.frame <= full.frame
        if fast.frozen:
            assert fast.frame < full.frame


def test_a_stuck_robot_ends_its_rollout_early():
    game = Game(load_game_spec("pathfinding"))
    ep = game.episode(1, "(go (dir self))")
    ep.stop_frozen = True
    ep.run()
    assert ep.frozen and ep.frame < 1000
    chase = Game(load_game_spec("chase")).episode(1, "(go (dir self))")  # the target keeps wandering
    chase.stop_frozen = True
    chase.run()
    assert not chase.frozen and chase.frame == chase.frames_limit
