"""The Runtime's rays over objects: sweep (vision blockers, targets), sees,
line_of_sight, beamcast; objects_of and body_gap."""
from __future__ import annotations

import math

import numpy as np
import pytest

from beyond_grid.engine import NONE, Game
from beyond_grid.world import MAXT, World
from tests.test_engine_helpers import Lv, empty, game_spec, place, tpl


def scene(objs, level=None, width=8, height=8):
    """objs: (template spec, x, y); every template distinct; returns the Sim."""
    templates = [t for t, _, _ in objs]
    spec = game_spec(templates, templates[0].name, width=width, height=height,
                     setup=[place(k, x, y) for k, (_, x, y) in enumerate(objs)])
    ep = Game(spec, level=level or empty(width, height)).episode(3)
    return ep.sim


def test_sweep_stops_at_vision_blockers_and_targets_only():
    sim = scene([(tpl("A", ("sphere", 0.4)), 0.0, 0.0),
                 (tpl("Wall", ("cuboid", 1.0, 1.0, 1.0), blocks_vision=True), 2.0, 0.0),
                 (tpl("C", ("sphere", 0.4)), 1.0, 0.0)])
    # the cuboid blocker, grown by 0.2: its face at x = 2 - 0.5 - 0.2; C is not a blocker
    assert sim.sweep(0, 1.0, 0.0) == pytest.approx(1.3)
    # with C as the target: C's circle, radius 0.2 + 0.2, from x = 0
    assert sim.sweep(0, 1.0, 0.0, target=2) == pytest.approx(0.6)
    assert sim.sweep(0, 1.0, 0.0, target_template=2) == pytest.approx(0.6)
    # backward: the arena's edge, shrunk by 0.2
    assert sim.sweep(0, -1.0, 0.0) == pytest.approx(3.8)
    # arrays give the same
    got = sim.sweep(0, np.array([1.0, -1.0]), np.array([0.0, 0.0]))
    assert got == pytest.approx([1.3, 3.8])


def test_cuboid_left_within_01_is_ignored_by_rays():
    sim = scene([(tpl("A", ("sphere", 0.4)), 0.0, 0.0),
                 (tpl("Box", ("cuboid", 0.2, 1.0, 1.0), blocks_vision=True), 0.25, 0.0)])
    # A's centre is inside the box grown by 0.2 ([−0.05, 0.55] in x): heading -x it leaves
    # within 0.05 -> ignored; heading +x it leaves after 0.55 -> stopped at once
    assert sim.sweep(0, -1.0, 0.0) == pytest.approx(3.8)
    assert sim.sweep(0, 1.0, 0.0) == 0.0


def test_sees_and_line_of_sight():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 4] = True                                       # x in [0, 1], y in [0, 1]
    sim = scene([(tpl("A", ("sphere", 0.4)), -2.0, 0.5), (tpl("B", ("sphere", 0.4)), 3.0, 0.5),
                 (tpl("C", ("sphere", 0.4)), -2.0, 3.0), (tpl("D", ("sphere", 0.4)), -1.5, 0.9)],
                level=Lv(solid))
    assert not sim.sees(0, 1) and not sim.line_of_sight(0, 1)        # the tile is between them
    assert sim.sees(0, 2) and sim.line_of_sight(0, 2)
    # within the hearing radius (0.75) sees is true; line_of_sight then needs the ray
    assert sim.sees(0, 3) and sim.line_of_sight(0, 3)
    assert sim.sees(0, 0)
    assert not sim.sees(NONE, 1) and not sim.line_of_sight(0, NONE)


def test_hearing_sees_through_walls():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 4] = True
    sim = scene([(tpl("A", ("sphere", 0.2)), -0.31, 0.5), (tpl("B", ("sphere", 0.2)), 0.35, 0.5)],
                level=Lv(solid))
    # 0.66 apart: heard (sees), but the ray from A (radius 0.1) meets the tile grown by 0.1 first
    assert sim.sees(0, 1)
    assert not sim.line_of_sight(0, 1)


def test_beamcast_first_object_any_kind():
    sim = scene([(tpl("A", ("sphere", 0.4)), 0.0, 0.0),
                 (tpl("Ghost", ("sphere", 0.4), passable=True), 2.0, 0.0),
                 (tpl("Far", ("sphere", 0.4)), 3.0, 0.0),
                 (tpl("Side", ("sphere", 0.4)), 1.0, 2.0)])
    assert sim.beamcast(0, 1.0, 0.0) == 1                    # passable ones count
    assert sim.beamcast(0, 0.0, 1.0) == NONE                 # Side is at x = 1: missed
    assert sim.beamcast(0, -1.0, 0.0) == NONE
    sim.put_on(1, 0)                                         # what A holds is skipped
    assert sim.beamcast(0, 1.0, 0.0) == 2
    sim.drop(0)
    assert sim.beamcast(0, 1.0, 0.0) == 1
    sim.set_position(1, 0.0, -2.0)                           # results follow moves
    assert sim.beamcast(0, 1.0, 0.0) == 2


def test_objects_of_and_body_gap():
    sim = scene([(tpl("A", ("sphere", 0.4)), 0.0, 0.0), (tpl("Box", ("cuboid", 1.0, 2.0, 1.0)), 2.0, 0.0),
                 (tpl("Box2", ("cuboid", 1.0, 1.0, 1.0)), 2.0, 3.0)])
    assert sim.objects() == (0, 1, 2) and sim.objects_of(1) == (1,) and sim.objects_of(7) == ()
    assert sim.body_gap(0, 1) == pytest.approx(2.0 - 0.5 - 0.2)          # circle-box
    assert sim.body_gap(1, 0) == pytest.approx(2.0 - 0.5 - 0.2)
    assert sim.body_gap(1, 2) == pytest.approx(3.0 - 1.0 - 0.5)          # box-box, Chebyshev
    assert sim.body_gap(0, 2) == pytest.approx(math.hypot(1.5, 2.5) - 0.2)
    assert sim.radius(1) == pytest.approx(0.75) and sim.speed(0) == 1.0


def test_more_rays_than_one_pybullet_call_takes():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 6] = True
    w = World(solid, 8, 8)
    a = np.linspace(-0.6, 0.6, 17001)
    d = w.sweep_many(0.0, 0.5, np.cos(a), np.sin(a), 0.2, np.full(17001, 3.8))
    assert d[8500] == pytest.approx(1.8)
    assert d[0] == MAXT and d[-1] == MAXT
    w.close()


def test_batched_sweeps_are_kept_per_block_and_match_fresh_casts():
    """A batch of k*32 rays gives, bit for bit, what its blocks give cast alone
    (the Sim keeps results per 32-ray block until something moves), and the
    kept results are read-only."""
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 4] = solid[2, 5] = True
    sim = scene([(tpl("A", ("sphere", 0.4)), -0.7, 0.3),
                 (tpl("Wall", ("cuboid", 1.0, 1.0, 1.0), blocks_vision=True), 2.0, -2.0)],
                level=Lv(solid))
    a = np.linspace(0.0, 2 * math.pi, 128, endpoint=False) + 0.01
    ux, uy = np.cos(a), np.sin(a)
    alone = []
    for c in range(4):
        sim._cache.clear()
        alone.append(np.array(sim.sweep(0, ux[32 * c:32 * (c + 1)], uy[32 * c:32 * (c + 1)])))
    sim._cache.clear()
    whole = sim.sweep(0, ux, uy)
    assert whole.tobytes() == np.concatenate(alone).tobytes()
    assert not whole.flags.writeable
    # blocks 1 and 3 known: only 0 and 2 are cast, the answer is the same
    sim._cache.clear()
    sim.sweep(0, ux[32:64], uy[32:64])
    sim.sweep(0, ux[96:], uy[96:])
    rays = sim.world.rays
    again = sim.sweep(0, ux, uy)
    assert again.tobytes() == whole.tobytes()
    assert sim.world.rays - rays <= 64 + 64      # at most the 64 unknown rays (and their 0.1 rule)
    assert sim.sweep(0, ux, uy).tobytes() == whole.tobytes()
