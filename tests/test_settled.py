"""Jumping over a settled world (Sim.settled, Episode.run) changes nothing:
the score, frame count and final state are, bit for bit, those of playing
every frame."""
from __future__ import annotations

import struct

import pytest

import dsl
from beyond_grid.engine import Game
from beyond_grid.registry import game_names, load_game_spec
from dsl.types import Type
from tests.programs import ProgramGen

STILL = ("(turn (dir self))", "(go (dir self))", "(go (- (dir self)))")


def _bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def _check(name: str, programs: int, frames: int, seeds: int) -> int:
    g = Game(load_game_spec(name))
    env = g.spec.player_template.env(effects=False)
    gen = ProgramGen(11 + len(name), env, max_depth=4)
    texts = list(STILL)
    while len(texts) < programs:
        texts.append(dsl.to_text(gen.gen(Type.ACTION, 0, ())))
    jumped = 0
    for text in texts:
        try:
            pol = g.compile(text)
        except dsl.DslError:
            continue
        for seed in g.spec.seeds[:seeds]:
            try:
                full = g.episode(seed, pol, frames=frames)
                full.run(jump=False)
            except Exception:       # noqa: BLE001 - a program that crashes does so either way
                continue
            fast = g.episode(seed, pol, frames=frames)
            fast.run()
            assert _bits(fast.score) == _bits(full.score), (name, seed, text)
            assert fast.frame == full.frame, (name, seed, text)
            assert fast.state.same_as(full.state), (name, seed, text)
            jumped += fast.jumped
    g.close()
    return jumped


@pytest.mark.parametrize("name", ["ButtonCheese", "Pathfinding", "Lawnmower"])
def test_jump_over_a_settled_world_changes_nothing(name):
    assert _check(name, programs=12, frames=600, seeds=2) > 0, "no rollout settled: the test tests nothing"


@pytest.mark.slow
@pytest.mark.parametrize("name", game_names())
def test_jump_over_a_settled_world_changes_nothing_every_game(name):
    _check(name, programs=20, frames=600, seeds=2)


def test_moving_world_does_not_settle():
    g = Game(load_game_spec("Chase"))          # its target keeps running
    ep = g.episode(g.spec.seeds[0], "(turn (dir self))", frames=300)
    ep.run()
    assert ep.jumped == 0 and ep.frame == 300
    g.close()


def test_no_jump_while_tracing_or_watching():
    g = Game(load_game_spec("ButtonCheese"))
    seed = g.spec.seeds[0]
    ep = g.episode(seed, "(turn (dir self))", frames=400)
    ep.run()
    assert ep.jumped > 0
    frames = []
    ep = g.episode(seed, "(turn (dir self))", frames=400, trace=frames.append)
    ep.run()
    assert ep.jumped == 0 and len(frames) == 400
    seen = []
    ep = g.episode(seed, "(turn (dir self))", frames=400)
    ep.run(stop=lambda e: seen.append(e.frame) and False)
    assert ep.jumped == 0 and len(seen) == 400
    g.close()


def test_python_programs_that_may_read_the_frame_count_never_jump():
    from tests.test_engine_helpers import empty
    from tests.test_engine_rules import bouncer_game
    g = Game(bouncer_game([]), level=empty(8, 8))
    assert not g.frame_blind
    ep = g.episode(3)
    ep.run()
    assert ep.jumped == 0 and ep.frame == 120
    assert Game(load_game_spec("ButtonCheese")).frame_blind
    dsl_game = Game(load_game_spec("ButtonCheese"))
    py = dsl_game.compile(lambda rt, me, b=(): (0, False, 0.0, 0.0))   # a Python policy
    ep = dsl_game.episode(dsl_game.spec.seeds[0], py, frames=300)
    ep.run()
    assert ep.jumped == 0 and ep.frame == 300


def test_frames_stepped_outside_run_are_not_compared_across():
    """settled() compares consecutive frames only: frames played by step()
    between two run() calls start its comparison afresh."""
    g = Game(load_game_spec("ButtonCheese"))
    seed = g.spec.seeds[0]
    full = g.episode(seed, "(turn (dir self))", frames=500)
    full.run(jump=False)
    ep = g.episode(seed, "(turn (dir self))", frames=500)
    ep.run(40)
    for _ in range(25):
        ep.step()
    ep.run(200)
    assert ep.frame == 200
    ep.run()
    assert ep.jumped > 0 and ep.frame == 500
    assert _bits(ep.score) == _bits(full.score) and ep.state.same_as(full.state)
    g.close()
