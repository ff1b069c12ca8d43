"""The whole-policy filters, the seed order, and the search against an
independent serial re-statement of the original's Search.BottomUp: the
same rollouts one by one with one worker, and the same discoveries, best per
length and best for any backend and worker count, with and without early
termination. Games are hand-built GameSpecs and a stub engine whose scores
are a fixed function of program and seed (with many ties)."""
import hashlib
import json
import math
import time

import numpy as np
import pytest

from dsl.syntax import parse, size
from dsl.types import Type
from synth.enumerate import Store
from synth.evaluate import SeedStats
from synth.filter import NO_MOVEMENT, NO_USE, TOO_SHORT, CandidateFilter, missing
from synth.grammar import search_grammar
from synth.matcher import Matcher
from synth.record import Recorder
from synth.search import SearchConfig, search
from tests.test_synth_enumerate import spec

O, B = Type.OBJECT, Type.BOOL
MAX = 7


# --- a stub engine -----------------------------------------------------------------

def stub_score(program: str, seed: int) -> float:
    h = hashlib.md5(f"{program}|{seed}".encode()).digest()
    return float(h[0] % 5 + min(size(parse(program)), 6) // 2)


class _Episode:
    def __init__(self, program, seed, delay):
        self.program, self.seed, self.delay, self.frame = program, seed, delay, 0
        self.jumped = 0

    def run(self, stop=None):
        if self.delay:
            time.sleep(self.delay)
        self.frame = 100
        if "rundist" in self.program and self.seed == 5:
            raise RuntimeError("stub engine failure")
        return stub_score(self.program, self.seed)


class StubGame:
    delay = 0.0

    def compile(self, text):
        if "(left (dir cat))" in text:
            raise ValueError("stub compile refusal")
        return text

    def episode(self, seed, policy):
        return _Episode(policy, seed, self.delay)

    def memo(self, max_mb):
        return None

    def close(self):
        pass


class SlowGame(StubGame):
    delay = 0.02


def stub_factory(source, file):
    return StubGame()


def slow_factory(source, file):
    return SlowGame()


def score_of(program, seed):
    """What the stub engine gives (errors as -inf)."""
    if "(left (dir cat))" in program or ("rundist" in program and seed == 5):
        return -math.inf
    return stub_score(program, seed)


GAME = spec(search={"length": MAX, "max_length": MAX}, policy="(go (left (from cat)))")


# --- the original, serially, straight from Search.cs ------------------------------------

def reference(sp, max_len, baseline=True, limit=None):
    g = search_grammar(sp)
    st = Store(g, Matcher(g), max_length=max_len, bound=False).build(max_len)
    filt = CandidateFilter(g)
    flat = [(st.text(i), st.length[i]) for n in range(1, max_len + 1) for i in st.bags[Type.ACTION][n]
            if filt.reason(st, i) is None][:limit]
    seeds = list(sp.seeds)
    n = len(seeds)
    f32 = np.float32
    means, tests = [f32(-1000.0)] * n, [0] * n
    best = [None] * max_len                       # (min-score, program, index)
    if baseline:
        text = sp.policies["original"]
        b = (min(score_of(text, s) for s in seeds), text, -1)
        for l in range(size(parse(text)) - 1, max_len):
            best[l] = b
    rollouts, mins = 0, []
    for idx, (text, length) in enumerate(flat):
        order = sorted(range(n), key=lambda k: (float(means[k]), k))
        sc = [-math.inf] * n
        for k in order:
            score = score_of(text, seeds[k])
            if score == -math.inf:        # an engine error: the search stops the candidate
                break
            sc[k] = score
            means[k] = f32((means[k] * f32(tests[k]) + f32(score)) / f32(tests[k] + 1))
            tests[k] += 1
            rollouts += 1
            if best[length - 1] is not None and score <= best[length - 1][0]:
                break
        m = min(sc)
        mins.append(m)
        for l in range(length - 1, max_len):
            if best[l] is None or m > best[l][0]:
                best[l] = (m, text, idx)
    disc, top = [], -math.inf
    for idx, m in enumerate(mins):
        if m > top:
            disc.append((idx, m, flat[idx][0]))
            top = m
    return {"flat": flat, "rollouts": rollouts, "discoveries": disc,
            "by_length": [(l + 1, b[1], b[0]) for l, b in enumerate(best) if b is not None]}


def run(sp=GAME, factory=stub_factory, **kw):
    kw.setdefault("heldout", False)
    kw.setdefault("workers", 1)
    records = []
    res = search(sp, SearchConfig(**kw), records.append, game_factory=factory)
    return res, records


def summary(res):
    return ([(d.index, d.score, d.program) for d in res.discoveries],
            [(r["length"], r["program"], r["score"]) for r in res.by_length],
            None if res.best is None else (res.best.program, res.best.score))


@pytest.fixture(scope="module")
def ref():
    return reference(GAME, MAX)


@pytest.fixture(scope="module")
def serial():
    return run(backend="serial")


# --- filters and seed order -------------------------------------------------------------

def test_whole_policy_filters_in_the_originals_order():
    g = search_grammar(spec(on_use="(reward 1)", sensors=(("cat", O, True), ("n", B, False)),
                            search={"length": 5, "max_length": 6, "min_length": 3}))
    st = Store(g, Matcher(g)).build(6)
    filt = CandidateFilter(g)
    by = {st.text(i): i for i in range(len(st.key))}
    assert filt.reason(st, by["(goto cat)"]) == TOO_SHORT
    assert filt.reason(st, by["(go (dir self))"]) == NO_USE
    assert filt.reason(st, by["(if n use (goto cat))"]) is None
    assert filt.reason(st, by["(if n use (go (dir self)))"]) == missing("cat")
    assert filt.reason(st, by["(if n use (turn (dir self)))"]) == NO_MOVEMENT
    assert filt.reject(st, by["(goto cat)"]) == TOO_SHORT and filt.counts[TOO_SHORT] == 1


def test_seed_stats_are_the_originals_running_means():
    s = SeedStats([3, 4, 5, 6])
    assert s.order() == (3, 4, 5, 6)                  # all untested: -1000, ties to the lower index
    s.add(4, 10.0)
    assert s.order() == (3, 5, 6, 4)                  # seed 4 tested: no longer -1000
    s.add(3, 20.0)
    s.add(4, 30.0)                                    # mean (10 + 30) / 2 = 20: tie with seed 3
    assert s.order() == (5, 6, 3, 4)
    s.add(5, 1.0 / 3.0)
    assert s.mean[5] == np.float32(1.0 / 3.0) and s.means()[4] == 20.0
    assert SeedStats([3, 4], learned=False).order() == (3, 4)


# --- the search against the reference ----------------------------------------------------

def test_serial_search_is_the_original_rollout_for_rollout(ref, serial):
    res, records = serial
    assert res.stopped == "exhausted"
    assert res.counters["candidates"] == res.counters["tested"] == len(ref["flat"])
    assert res.counters["rollouts"] == ref["rollouts"]
    assert res.counters["baseline_rollouts"] == len(GAME.seeds)
    disc, by_length, best = summary(res)
    assert disc == ref["discoveries"]
    assert by_length == ref["by_length"]
    assert res.baseline.program == "(go (left (from cat)))" and res.baseline.size == 4
    assert [d.tests for d in res.discoveries] == [d.index + 1 for d in res.discoveries]
    assert res.counters["errors"] > 0          # compile refusals and engine failures were recorded


@pytest.mark.parametrize("backend, workers", [("local", 1), ("local", 3)])
def test_every_worker_count_finds_the_same(ref, serial, backend, workers):
    res, _ = run(backend=backend, workers=workers)
    assert summary(res) == summary(serial[0])
    assert res.counters["tested"] == len(ref["flat"])
    if workers == 1:
        assert res.counters["rollouts"] == ref["rollouts"]


def test_ray_finds_the_same(serial):
    pytest.importorskip("ray")
    res, _ = run(backend="ray", workers=2)
    assert summary(res) == summary(serial[0])


def test_early_termination_changes_nothing_but_the_work(serial):
    full, _ = run(backend="serial", early_stop=False)
    assert summary(full) == summary(serial[0])
    res = serial[0]
    assert res.counters["rollouts"] < full.counters["rollouts"]
    assert full.counters["cut"] == full.counters["errors"]


def test_known_baseline_scores_stand_for_its_rollouts(serial):
    scores = {int(k): v for k, v in serial[0].baseline.scores.items()}
    res, records = run(backend="serial", baseline_scores=scores)
    assert summary(res) == summary(serial[0])
    assert res.counters["rollouts"] == serial[0].counters["rollouts"]
    assert res.counters["baseline_rollouts"] == 0
    assert res.baseline == serial[0].baseline
    assert [r for r in records if r["event"] == "baseline"]
    with pytest.raises(ValueError, match="no score for seed"):
        run(backend="serial", baseline_scores={k: v for k, v in list(scores.items())[1:]})
    with pytest.raises(ValueError, match="baseline_scores"):
        SearchConfig(baseline_scores={"x": 1.0}).check()
    with pytest.raises(ValueError, match="baseline_scores"):
        SearchConfig(baseline_scores={1: "high"}).check()


def test_without_the_baseline():
    res, records = run(backend="serial", baseline=False)
    ref = reference(GAME, MAX, baseline=False)
    assert summary(res)[:2] == (ref["discoveries"], ref["by_length"])
    assert res.baseline is None and not [r for r in records if r["event"] == "baseline"]
    assert res.counters["rollouts"] == ref["rollouts"]


def test_a_strong_baseline_stands():
    sp = spec(search={"length": 5, "max_length": 5}, policy="(go (left (from cat)))")
    ref = reference(sp, 5)
    res, _ = run(sp, backend="serial")
    assert summary(res)[:2] == (ref["discoveries"], ref["by_length"])
    assert res.counters["rollouts"] == ref["rollouts"]
    if res.best.source == "baseline":
        assert all(d.score <= res.baseline.score for d in res.discoveries if d.size >= res.baseline.size)


def test_a_baseline_longer_than_the_bound_is_neither_threshold_nor_best():
    long = "(if (== none cat) (go (dir self)) (if (< constant (distance self cat)) (goto cat) (go (from cat))))"
    sp = spec(search={"length": MAX, "max_length": MAX}, policy=long)
    ref = reference(sp, MAX)
    res, _ = run(sp, backend="serial")
    assert res.baseline.size == 18 and res.best.source == "search"
    assert summary(res)[:2] == (ref["discoveries"], ref["by_length"])
    assert res.counters["rollouts"] == ref["rollouts"]
    assert all(r["source"] == "search" for r in res.by_length)


def test_candidate_cap_is_a_prefix_of_the_search():
    res, _ = run(backend="local", workers=2, max_candidates=15)
    ref = reference(GAME, MAX, limit=15)
    assert res.stopped == "candidates" and res.counters["tested"] == 15
    assert summary(res)[:2] == (ref["discoveries"], ref["by_length"][:len(summary(res)[1])])


def test_a_time_budget_settles_a_prefix():
    res, _ = run(factory=slow_factory, backend="local", workers=2, minutes=0.01, max_size=9)
    assert res.stopped == "time"
    k = res.counters["tested"]
    assert k > 0
    ref = reference(spec(search={"length": 9, "max_length": 9}, policy="(go (left (from cat)))"), 9, limit=k)
    assert [(d.index, d.score) for d in res.discoveries] == [(i, m) for i, m, _ in ref["discoveries"]]


def test_records_and_held_out_seeds(serial):
    res, records = run(backend="serial", heldout=True)
    events = [r["event"] for r in records]
    assert events[0] == "start" and events[1] == "baseline" and events[-1] == "end"
    bests = [r for r in records if r["event"] == "best"]
    scores = [records[1]["score"]] + [r["best_score"] for r in bests]
    assert scores == sorted(set(scores))          # each a strict improvement on the last
    assert res.best.program == (bests[-1]["best_program"] if bests else res.baseline.program)
    assert res.heldout["seeds"] == GAME.heldout_seeds(len(GAME.seeds))
    assert res.heldout["min"] == min(score_of(res.best.program, s) for s in res.heldout["seeds"])
    assert records[0]["grammar"][:3] == ["#0", "go", "goto"]
    json.dumps(res.to_json())                     # no infinities left
    errors = [r for r in records if r["event"] == "error"]
    assert any("compile" in r["error"] for r in errors) and any("rollout" in r["error"] for r in errors)


def test_recorder_writes_history_best_and_summary(tmp_path):
    rec = Recorder(tmp_path / "out", quiet=True)
    res = search(GAME, SearchConfig(backend="serial", heldout=False), rec, game_factory=stub_factory)
    files = rec.finish(res, picture=False)
    lines = [json.loads(x) for x in (tmp_path / "out" / "history.jsonl").read_text().splitlines()]
    assert lines[0]["event"] == "start" and lines[-1]["event"] == "end"
    assert (tmp_path / "out" / "best.dsl").read_text().strip() == res.best.program
    summary_json = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary_json["best"]["program"] == res.best.program
    assert len(summary_json["discoveries"]) == len(res.discoveries)
    assert str(tmp_path / "out" / "progress.png") in files


def test_recorder_lines_and_a_baseline_that_is_no_best(tmp_path):
    import io
    long = "(if (== none cat) (go (dir self)) (if (< constant (distance self cat)) (goto cat) (go (from cat))))"
    stream = io.StringIO()
    rec = Recorder(tmp_path / "o", stream=stream)
    res = search(spec(policy=long), SearchConfig(backend="serial", heldout=False, snapshot_every=1e9), rec,
                 game_factory=stub_factory)
    rec.finish(res, picture=False)
    lines = stream.getvalue().splitlines()
    assert "BASELINE" in lines[0] and "(size 18)" in lines[0]
    assert any(" NEW " in x for x in lines[1:])
    assert (tmp_path / "o" / "best.dsl").read_text().strip() == res.best.program != long


def test_config_is_checked():
    with pytest.raises(ValueError, match="--minutes"):
        SearchConfig(minutes=0).check()
    with pytest.raises(ValueError, match="--seed-order"):
        SearchConfig(seed_order="random").check()
    with pytest.raises(ValueError, match="an end"):
        search(spec(search={"length": 5}), SearchConfig(backend="serial"), game_factory=stub_factory)
    with pytest.raises(KeyError, match="bogus"):
        search(GAME, SearchConfig(backend="serial", disabled=("bogus",)), game_factory=stub_factory)
