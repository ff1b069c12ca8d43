"""The static filter, the evaluator (minimum over seeds, early termination,
the in-rollout bound, seed order) and the search: early termination never
changes the result, and every backend and worker count finds the same best."""
import math

import pytest

from beyond_grid.game import Game
from beyond_grid.registry import load_game_spec
from beyond_grid.spec import parse_spec
from dsl.syntax import parse, to_text
from synth.antipatterns import ANTIPATTERNS
from synth.enumerate import Enumerator, Grammar
from synth.evaluate import Evaluator, Rollout, SeedOrder, out_of_race
from synth.filter import NO_MOVEMENT, NO_USE, StaticFilter
from synth.patterns import AntipatternSet
from synth.search import SearchConfig, search

# A small, short Chase: 240 frames, 3 seeds; the first 34 candidates (sizes up
# to 6) hold several improvements, ties and candidates cut on different seeds.
TINY = """
name: TinyChase
summary: a small, short Chase for the search tests
frames: 240
seeds: 3
arena: {size: [10, 10]}
level:
  - boxes: {count: 1, size: [[1, 2], [1, 2]], margin: 1.0}
objects:
  - name: robot
    shape: cylinder
    radius: 0.5
    character:
      speed: 3.0
      turn_rate: 180
      controller: policy
      sensors:
        target: {nearest: target}
  - name: target
    shape: sphere
    radius: 0.45
    spawn: {away_from: {object: robot, distance: 3}}
    character:
      speed: 1.5
      turn_rate: 360
      controller: {builtin: wander, turn_every: [20, 60], avoid: 1.5}
events:
  - on: contact
    between: [robot, target]
    cooldown: 5
    do:
      - reward: 1
reward_per_frame: 1
"""
SIZE = 6


@pytest.fixture(scope="module")
def tiny():
    return parse_spec(TINY, "tinychase.yaml")


@pytest.fixture(scope="module")
def brute(tiny):
    """Every candidate scored on every seed, the slow obvious way."""
    game = Game(tiny)
    ap = AntipatternSet(ANTIPATTERNS, facts={"has_use": tiny.has_use})
    filt = StaticFilter(tiny.has_use)
    rows = []
    for node in Enumerator(Grammar.of(tiny.signature()), ap).candidates(SIZE):
        if filt.reject(node) is None:
            rows.append((to_text(node), game.evaluate(to_text(node))["scores"]))
    game.close()
    return rows


def run(tiny, **kw):
    kw.setdefault("max_size", SIZE)
    kw.setdefault("heldout", False)
    records = []
    res = search(tiny, SearchConfig(**kw), records.append)
    return res, records


# --- static filter ------------------------------------------------------------------------

def test_static_filter():
    f = StaticFilter(has_use=False)
    assert f.reject(parse("use")) == NO_MOVEMENT
    assert f.reject(parse("(if (< 2.5 power) use use)")) == NO_MOVEMENT
    assert f.reject(parse("(goto target)")) is None
    g = StaticFilter(has_use=True)
    assert g.reject(parse("(goto target)")) == NO_USE
    assert g.reject(parse("(if (< 2.5 (distance self b)) (goto b) use)")) is None
    assert g.reject(parse("(if (< 2.5 (distance self b)) (go (dir self)) use)")) is None
    assert (f.counts, g.counts) == ({NO_MOVEMENT: 2, NO_USE: 0}, {NO_MOVEMENT: 0, NO_USE: 1})


def test_buttoncheese_candidates_all_press_and_move():
    spec = load_game_spec("ButtonCheese")
    assert spec.has_use
    res = search(spec, SearchConfig(max_size=7, max_candidates=0, heldout=False))
    assert res.counters["candidates"] == 0 and res.stopped == "candidates"
    ap = AntipatternSet(ANTIPATTERNS, facts={"has_use": True})
    f = StaticFilter(True)
    kept = [n for n in Enumerator(Grammar.of(spec.signature()), ap).candidates(7) if f.reject(n) is None]
    assert kept and f.counts[NO_USE] > 0 and f.counts[NO_MOVEMENT] > 0
    for n in kept:
        ops = {m.op for m in n.walk()}
        assert "use" in ops and ops & {"go", "goto"}


# --- the evaluator ------------------------------------------------------------------------

def test_out_of_race_breaks_ties_by_enumeration_order():
    assert out_of_race(1.0, 2.0, index=5, best_index=9)
    assert not out_of_race(2.0, 2.0, index=5, best_index=9)     # earlier: still wins a tie
    assert out_of_race(2.0, 2.0, index=9, best_index=5)
    assert not out_of_race(3.0, 2.0, index=9, best_index=5)


def test_rollout_stops_only_when_the_bound_says_it_cannot_matter(tiny):
    ev = Evaluator(tiny.source, tiny.file)
    full = ev.rollout(Rollout(0, "(goto none)", 1))
    assert full.done and full.score == 0 and full.frames == 240
    # 0 points so far + 1 a frame for 239 frames <= 300: no hope, stop at once
    hopeless = ev.rollout(Rollout(0, "(goto none)", 1, threshold=300))
    assert not hopeless.done and hopeless.frames == 1 and hopeless.score <= 300
    # a threshold it can still reach: runs to the end, same score
    fine = ev.rollout(Rollout(0, "(goto target)", 1, threshold=0))
    ref = ev.rollout(Rollout(0, "(goto target)", 1))
    assert fine.done and fine.score == ref.score == 1
    # strict: a tie with a later best is not out of the race
    tie = ev.rollout(Rollout(0, "(goto target)", 1, threshold=1, strict=True))
    assert tie.done and tie.score == 1
    assert Evaluator(tiny.source, tiny.file, bound_stop=False).rollout(
        Rollout(0, "(goto none)", 1, threshold=300)).done
    ev.close()


def test_rollout_reports_errors_instead_of_raising(tiny):
    ev = Evaluator(tiny.source, tiny.file)
    bad = ev.rollout(Rollout(0, "(goto cat)", 1))
    assert bad.error and "cat" in bad.error and not bad.done


def test_seed_order_learns_hardest_first():
    order = SeedOrder([1, 2, 3, 4])
    assert order.order() == (1, 2, 3, 4)
    order.killed(3)
    assert order.order() == (3, 1, 2, 4)
    order.new_best({1: 5.0, 2: 2.0, 3: 4.0, 4: 2.0})
    assert order.order() == (2, 4, 3, 1)
    fixed = SeedOrder([1, 2, 3], learned=False)
    fixed.killed(3)
    fixed.new_best({1: 9.0, 2: 0.0, 3: 1.0})
    assert fixed.order() == (1, 2, 3)


# --- early termination never changes the result -----------------------------------------------

def expected_best(rows):
    best = None
    for i, (text, scores) in enumerate(rows):
        if best is None or min(scores) > best[2]:
            best = (i, text, min(scores))
    return best


@pytest.fixture(scope="module")
def serial(tiny):
    """The default search in this process: (result, records)."""
    return run(tiny, workers=0)


@pytest.fixture(scope="module")
def serial_heldout(tiny):
    """The same with held-out scoring: the reference for other backends."""
    return summary(run(tiny, workers=0, heldout=True)[0])


def test_early_termination_finds_what_full_evaluation_finds(tiny, brute, serial):
    i, text, score = expected_best(brute)
    assert score > 0 and len(brute) == 34
    # the set has ties (the earliest must win them) and more than one improvement
    assert len({min(s) for _t, s in brute}) < len(brute)
    assert len({min(s) for _t, s in brute[: i + 1]}) > 2
    full, _ = run(tiny, workers=0, early_stop=False)
    fast, records = serial
    fixed, _ = run(tiny, workers=0, seed_order="fixed", bound_stop=False)
    for res in (full, fast, fixed):
        assert (res.best.index, res.best.program, res.best.score) == (i, text, score)
        assert res.best.scores == {str(s): v for s, v in zip((1, 2, 3), brute[i][1])}
        assert res.counters["tested"] == len(brute)
    assert full.counters["rollouts"] == 3 * len(brute)
    assert fast.counters["rollouts"] < full.counters["rollouts"]
    assert fast.counters["cut"] > 0
    # the history: every new best is a real improvement or an earlier tie
    bests = [r for r in records if r["event"] == "best"]
    assert bests[-1]["best_program"] == text
    assert [b["best_score"] for b in bests] == sorted(b["best_score"] for b in bests)
    assert records[0]["event"] == "start" and records[-1]["event"] == "end"


def test_every_new_best_was_scored_in_full(brute, serial):
    scores = dict(brute)
    _res, records = serial
    for r in records:
        if r["event"] == "best":
            assert r["scores"] == {str(s): v for s, v in zip((1, 2, 3), scores[r["best_program"]])}


# --- any backend, any worker count ------------------------------------------------------------

def summary(res):
    return (res.best.index, res.best.program, res.best.score, res.best.scores, res.counters["tested"],
            res.heldout)


def test_results_are_identical_for_any_worker_count(tiny, serial_heldout):
    want = serial_heldout
    assert want[5]["seeds"] == [100001, 100002, 100003]
    for workers in (1, 2):
        res, _ = run(tiny, workers=workers, backend="local", heldout=True)
        assert summary(res) == want, workers


def test_results_are_identical_on_ray(tiny, serial_heldout):
    pytest.importorskip("ray", reason="Ray is the 'cluster' extra; not installed here")
    want = serial_heldout
    res, _ = run(tiny, workers=2, backend="ray", heldout=True)
    assert summary(res) == want


def test_time_budget_and_candidate_limit_end_the_search(tiny):
    res, records = run(tiny, workers=1, max_size=None, minutes=0.05)
    assert res.stopped == "time" and 2.5 <= res.elapsed < 20
    assert records[-1]["event"] == "end" and records[-1]["stopped"] == "time"
    res2, _ = run(tiny, workers=0, max_candidates=5)
    assert res2.stopped == "candidates" and res2.counters["tested"] == 5


def test_config_is_checked():
    with pytest.raises(ValueError):
        SearchConfig().check()                      # no end
    with pytest.raises(ValueError):
        SearchConfig(max_size=0).check()
    with pytest.raises(ValueError):
        SearchConfig(minutes=-1).check()
    with pytest.raises(ValueError):
        SearchConfig(max_size=3, seed_order="random").check()
    assert math.isfinite(SearchConfig(max_size=3).max_size)


def test_a_dead_worker_is_reported(tiny):
    import os
    import signal as sig
    from synth.pool import ForkPool, PoolError
    pool = ForkPool(tiny.source, tiny.file, workers=1)
    try:
        os.kill(pool._procs[0].pid, sig.SIGKILL)
        pool._procs[0].join(5)
        pool.submit(Rollout(0, "(goto target)", 1))
        with pytest.raises(PoolError, match="died"):
            pool.next(timeout=0.2)
    finally:
        pool.close()


def test_ray_backend_without_ray_says_how_to_get_it(tiny, monkeypatch):
    import sys
    from synth.pool import PoolError, make_pool
    monkeypatch.setitem(sys.modules, "ray", None)     # `import ray` now fails
    with pytest.raises(PoolError, match=r"beyond-grid\[cluster\]"):
        make_pool("ray", tiny.source, tiny.file, 2)
