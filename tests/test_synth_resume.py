"""Checkpoints and resume, and workers that die: on the stub engine of
tests/test_synth_search.py, a search interrupted anywhere and resumed from its
state.json, or one whose worker is killed mid-rollout, ends with the
uninterrupted search's discoveries, best per length, best and test count."""
import json
import math
import multiprocessing as mp
import os
import signal
import threading
import time

import pytest

from synth.pool import MAX_TRIES, ForkPool
from synth.record import Recorder
from synth.search import ResumeError, SearchConfig, load_state, search
from tests.test_synth_search import GAME, StubGame, slow_factory, stub_factory, summary


def outcome(res):
    return summary(res) + ([d.tests for d in res.discoveries], res.counters["tested"], res.stopped)


@pytest.fixture(scope="module")
def whole():
    return search(GAME, SearchConfig(backend="serial", heldout=False), game_factory=stub_factory)


class Interrupt:
    """on_record that raises KeyboardInterrupt (a Ctrl-C) at its n-th record of `event`."""

    def __init__(self, n, event="best"):
        self.n, self.event, self.seen = n, event, 0

    def __call__(self, rec):
        if rec["event"] == self.event:
            self.seen += 1
            if self.seen == self.n:
                raise KeyboardInterrupt


@pytest.mark.parametrize("n", [1, 2, 3])
def test_interrupted_and_resumed_equals_uninterrupted(tmp_path, whole, n):
    cp = tmp_path / "state.json"
    cfg = SearchConfig(backend="serial", heldout=False)
    first = search(GAME, cfg, Interrupt(n), game_factory=stub_factory, checkpoint=cp)
    assert first.stopped == "interrupted"
    state = load_state(cp)
    assert 0 < state["settled"] < whole.counters["tested"]
    recs = []
    res = search(GAME, cfg, recs.append, game_factory=stub_factory, checkpoint=cp, resume=state)
    assert outcome(res) == outcome(whole)
    assert recs[0]["event"] == "start" and recs[0]["resumed"] and recs[1]["event"] == "resume"
    assert load_state(cp)["final"] and load_state(cp)["settled"] == whole.counters["tested"]


def test_resumed_twice_and_resuming_a_finished_search(tmp_path, whole):
    cp = tmp_path / "state.json"
    cfg = SearchConfig(backend="serial", heldout=False)
    search(GAME, cfg, Interrupt(2), game_factory=stub_factory, checkpoint=cp)
    search(GAME, cfg, Interrupt(1), game_factory=stub_factory, checkpoint=cp, resume=load_state(cp))
    res = search(GAME, cfg, game_factory=stub_factory, checkpoint=cp, resume=load_state(cp))
    assert outcome(res) == outcome(whole)
    again = search(GAME, cfg, game_factory=stub_factory, checkpoint=cp, resume=load_state(cp))
    assert outcome(again) == outcome(whole) and again.counters["rollouts"] == res.counters["rollouts"]


def test_seed_means_are_restored_exactly(tmp_path):
    cp = tmp_path / "state.json"
    cfg = SearchConfig(backend="serial", heldout=False)
    search(GAME, cfg, Interrupt(3), game_factory=stub_factory, checkpoint=cp)
    state = load_state(cp)
    recs = []
    search(GAME, cfg, recs.append, game_factory=stub_factory, resume=state)
    resume = next(r for r in recs if r["event"] == "resume")
    assert resume["seed_means"] == {s: m for s, (m, _n) in state["seed_stats"].items()}


def test_resume_refuses_another_search(tmp_path):
    cp = tmp_path / "state.json"
    search(GAME, SearchConfig(backend="serial", heldout=False), Interrupt(1), game_factory=stub_factory,
           checkpoint=cp)
    state = load_state(cp)
    with pytest.raises(ResumeError, match="max_size"):
        search(GAME, SearchConfig(backend="serial", max_size=5), game_factory=stub_factory, resume=state)
    with pytest.raises(ResumeError, match="no checkpoint"):
        load_state(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ResumeError, match="unreadable"):
        load_state(tmp_path / "bad.json")


def test_recorder_appends_after_a_cut_line(tmp_path):
    rec = Recorder(tmp_path, quiet=True)
    res = search(GAME, SearchConfig(backend="serial", heldout=False), rec, game_factory=stub_factory,
                 checkpoint=rec.checkpoint)
    rec.finish(res, picture=False)
    hist = tmp_path / "history.jsonl"
    n = len(hist.read_text().splitlines())
    with open(hist, "a") as f:
        f.write('{"event": "snap')           # a kill mid-line
    rec2 = Recorder(tmp_path, quiet=True, append=True)
    assert rec2.points                       # the progress picture's points are read back
    search(GAME, SearchConfig(backend="serial", heldout=False), rec2, game_factory=stub_factory,
           resume=load_state(rec2.checkpoint))
    rec2.finish(res, picture=False)
    lines = hist.read_text().splitlines()
    assert len(lines) > n + 1 and lines[n] == '{"event": "snap'
    assert all(json.loads(x) for x in lines[n + 1:])


# --- workers that die -----------------------------------------------------------------

class DyingGame(StubGame):
    """Kills its own process (as the OOM killer would) the first time it plays
    a given program on a given seed; `always` every time."""
    delay = 0.005
    marker = None
    always = False

    def episode(self, seed, policy):
        if policy == "(goto cat)" and seed == 3 and (self.always or not os.path.exists(self.marker)):
            open(self.marker, "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
        return super().episode(seed, policy)


def dying_factory(source, file):
    return DyingGame()


def test_a_worker_killed_mid_rollout_is_replaced(tmp_path, whole):
    DyingGame.marker = str(tmp_path / "died")
    recs = []
    res = search(GAME, SearchConfig(backend="local", workers=2, heldout=False), recs.append,
                 game_factory=dying_factory)
    assert os.path.exists(DyingGame.marker)
    notes = [r for r in recs if r["event"] == "worker"]
    assert len(notes) == 1 and "run again" in notes[0]["message"] and "signal 9" in notes[0]["message"]
    assert res.counters["worker_restarts"] == 1
    assert not any("worker died" in r["error"] for r in recs if r["event"] == "error")
    assert summary(res) == summary(whole) and res.counters["tested"] == whole.counters["tested"]


def test_a_rollout_that_kills_every_worker_is_an_error(tmp_path):
    DyingGame.marker, DyingGame.always = str(tmp_path / "died"), True
    try:
        recs = []
        res = search(GAME, SearchConfig(backend="local", workers=2, heldout=False), recs.append,
                     game_factory=dying_factory)
    finally:
        DyingGame.always = False
    assert len([r for r in recs if r["event"] == "worker"]) == MAX_TRIES
    errs = [r for r in recs if r["event"] == "error"]
    assert any(r["program"] == "(goto cat)" and "worker died" in r["error"] for r in errs)
    assert res.stopped == "exhausted" and math.isfinite(res.best.score)


def _workers():
    return [p for p in mp.active_children() if p.name.startswith("synth-worker-")]


def test_os_kill_of_a_pool_worker_during_a_search(whole):
    recs = []
    killed = []

    def killer():
        deadline = time.time() + 30
        while time.time() < deadline and not killed:
            if sum(r["event"] == "best" for r in recs) >= 1 and _workers():
                victim = _workers()[0]
                os.kill(victim.pid, signal.SIGKILL)
                killed.append(victim.pid)
            time.sleep(0.01)

    t = threading.Thread(target=killer, daemon=True)
    t.start()
    res = search(GAME, SearchConfig(backend="local", workers=2, heldout=False), recs.append,
                 game_factory=slow_factory)
    t.join(timeout=5)
    assert killed, "no worker to kill"
    notes = [r for r in recs if r["event"] == "worker"]
    assert len(notes) == 1 and str(killed[0]) in notes[0]["message"]
    assert summary(res) == summary(whole) and res.counters["tested"] == whole.counters["tested"]


def test_fork_pool_gives_every_result_after_a_kill():
    from synth.evaluate import Rollout
    pool = ForkPool("", "stub", 2, slow_factory)
    try:
        tasks = [Rollout(i, "(go (dir cat))", 3 + i % 3) for i in range(12)]
        for t in tasks:
            pool.submit(t)
        os.kill(pool.pids()[1], signal.SIGKILL)
        got = []
        deadline = time.time() + 30
        while pool.pending() and time.time() < deadline:
            r = pool.next(timeout=0.5)
            if r is not None:
                got.append((r.index, r.seed, r.error))
        assert sorted(got) == sorted((t.index, t.seed, None) for t in tasks)
        assert len(pool.notes()) == 1 and len(pool.pids()) == 2
    finally:
        pool.close()
