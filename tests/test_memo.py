"""The behavioural memo (beyond_grid.memo, dsl.frames) changes no score.

Every candidate scored through the memo gets, bit for bit, the score of its
plain rollout; a search gives the same best, per-seed scores, discoveries and
test counts with and without it, on every game.
"""
from __future__ import annotations

import math
import re
import struct

import pytest

import dsl
from beyond_grid.engine import Game
from beyond_grid.memo import TrajectoryMemo, _Replay, _SeedMemo
from beyond_grid.registry import game_names, load_game_spec
from beyond_grid.spec import parse_spec
from dsl.frames import NotPlannable, frame_plan
from dsl.types import Type
from tests.programs import ProgramGen

FAST = ("ButtonCheese", "MouseCats", "Lawnmower")


def _bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def _programs(game: Game, seed: int, n: int) -> list[str]:
    """Random policies for the game's player, plus variants that act exactly
    or partly like them (the memo's hits and branches)."""
    spec = game.spec
    env = spec.player_template.env(effects=False)
    gen = ProgramGen(seed, env, max_depth=4)
    out = ["(go (dir self))"]
    for name in ("original", "reference"):
        p = (spec.policies or {}).get(name)
        if p:
            out.append(p)
    base = list(out)
    while len(out) < n:
        node = gen.gen(Type.ACTION, 0, ())
        text = dsl.to_text(node)
        out.append(text)
        other = base[len(out) % len(base)]
        out.append(f"(if (< constant constant) {other} {text})")          # acts exactly like text
        out.append(f"(if (< (raydist (dir self)) constant) {other} {text})")  # like text, then not
    return out[:n]


def _game(name: str) -> Game:
    return Game(load_game_spec(name))


def _check_game(name: str, programs: int, frames: int, seeds: int = 2, memo_mb: float = 256.0):
    g = _game(name)
    memo = TrajectoryMemo(g, memo_mb, frames=frames)
    hits = checked = planned = 0
    for text in _programs(g, 7 + len(name), programs):
        try:
            pol = g.compile(text)
        except dsl.DslError:
            continue
        for seed in g.spec.seeds[:seeds]:
            try:
                plain = g.episode(seed, pol, frames=frames).run(jump=False)
            except Exception:       # noqa: BLE001 - a program that crashes: the memo must give up too
                assert memo.run(seed, pol) is None, text
                continue
            got = memo.run(seed, pol)
            if got is None:
                continue
            planned += 1
            assert _bits(got.score) == _bits(plain), (name, seed, text, got, plain)
            hits += got.hit
            checked += got.checked
    g.close()
    return planned, hits, checked


@pytest.mark.parametrize("name", FAST)
def test_memo_scores_are_plain_scores(name):
    planned, hits, checked = _check_game(name, programs=24, frames=240)
    assert planned >= 20
    assert hits >= 3 and checked > 0       # the memo was used, not bypassed


@pytest.mark.slow
@pytest.mark.parametrize("name", game_names())
def test_memo_scores_are_plain_scores_every_game(name):
    planned, hits, checked = _check_game(name, programs=30, frames=300, seeds=2)
    assert planned >= 20
    assert hits >= 3 and checked > 0


def test_memo_exact_with_eviction():
    """A memo far too small for its trajectories evicts and stays exact."""
    g = _game("MouseCats")
    memo = TrajectoryMemo(g, 0.05, frames=300)
    for text in _programs(g, 3, 18):
        pol = g.compile(text)
        for seed in g.spec.seeds[:2]:
            got = memo.run(seed, pol)
            plain = g.episode(seed, pol, frames=300).run()
            if got is not None:
                assert _bits(got.score) == _bits(plain), text
    assert memo.evicted > 0
    assert memo.bytes <= memo.max_bytes + 2 ** 20
    g.close()


def test_plan_actions_are_the_compiled_actions_bit_for_bit():
    """dsl.frames over recorded calls = the compiled program at each call."""
    g = _game("ButtonCheeseCats")
    memo = TrajectoryMemo(g, 256.0, frames=200)
    seed = g.spec.seeds[0]
    memo.run(seed, g.compile(g.spec.policies["original"]))
    sm: _SeedMemo = memo.seeds[seed]
    node = sm.root
    assert node is not None and node.n > 100
    rp = _Replay(g, g.initial_state(seed))
    env = g.spec.player_template.env(effects=False)
    gen = ProgramGen(11, env, max_depth=5)
    done = 0
    for _ in range(120):
        prog = gen.gen(Type.ACTION, 0, ())
        try:
            plan = frame_plan(prog, env)
        except NotPlannable:
            continue
        fn = dsl.compile_expr(prog, env, expected=Type.ACTION)

        class Fr:
            n = node.n
            me = node.obj
            hx = node.hx
            hy = node.hy

            @staticmethod
            def leaf(n, f, t):
                return sm.leaf_values(node, 0, node.n, f, t)
        try:
            bnf, use, ax, ay = plan(Fr)
        except Exception:       # noqa: BLE001 - a leaf that raises: the memo gives up on it
            continue
        for j in range(node.n):
            rp.show(node, j, int(node.obj[j]))
            act = fn(rp, int(node.obj[j]), ()) or (0, False, 0.0, 0.0)
            assert (int(bnf[j]), bool(use[j]), _bits(ax[j]), _bits(ay[j])) == \
                (int(act[0]), bool(act[1]), _bits(act[2]), _bits(act[3])), (dsl.to_text(prog), j)
        done += 1
    assert done >= 30
    g.close()


def test_random_and_effect_programs_are_not_planned():
    g = _game("MouseCats")
    env = g.spec.player_template.env(effects=False)
    with pytest.raises(NotPlannable):
        frame_plan(dsl.parse("(if coin (goto cat) (go (dir self)))"), env)
    memo = TrajectoryMemo(g, 64.0, frames=50)
    pol = g.compile("(if coin (goto cat) (go (dir self)))")
    assert memo.run(g.spec.seeds[0], pol) is None
    g.close()


def _small(name: str, frames: int) -> str:
    text = load_game_spec(name).source
    return re.sub(r"(?m)^frames:\s*\d+", f"frames: {frames}", text)


def _search(source: str, file: str, memo_mb: float, workers: int = 0, backend: str = "local",
            max_size: int = 6):
    from beyond_grid.engines import engine_factory
    from synth.search import SearchConfig, search
    spec = parse_spec(source, file)
    cfg = SearchConfig(max_size=max_size, min_size=1, seeds=3, workers=workers, backend=backend,
                       heldout=False, memo_mb=memo_mb, prefetch=False)
    return search(spec, cfg, game_factory=engine_factory("pybullet"))     # the memo is the reference's


def _same_search(a, b, counts=("tested", "candidates", "cut", "rollouts", "frames", "errors")):
    assert a.best.program == b.best.program
    assert a.best.scores == b.best.scores
    assert [(d.program, d.score, d.index) for d in a.discoveries] == \
        [(d.program, d.score, d.index) for d in b.discoveries]
    for k in counts:
        assert a.counters[k] == b.counters[k], k
    assert a.by_length == b.by_length


@pytest.mark.parametrize("name,size", [("ButtonCheese", 8), ("Dodgeball", 6)])
def test_search_with_and_without_memo_is_the_same(name, size):
    src = _small(name, 300)
    file = f"{name.lower()}.yaml"
    plain = _search(src, file, 0.0, max_size=size)
    memo = _search(src, file, 512.0, max_size=size)
    assert plain.counters["tested"] >= 10
    _same_search(plain, memo)
    assert memo.counters["frames_simulated"] < plain.counters["frames_simulated"]


@pytest.mark.slow
@pytest.mark.parametrize("name", game_names())
def test_search_with_and_without_memo_every_game(name):
    src = _small(name, 400)
    file = f"{name.lower()}.yaml"
    _same_search(_search(src, file, 0.0), _search(src, file, 512.0))


def test_search_memo_same_with_workers():
    src = _small("MouseCats", 300)
    plain = _search(src, "mousecats.yaml", 0.0)
    forked = _search(src, "mousecats.yaml", 512.0, workers=2)
    # with two workers the seed orders, and so the rollouts, depend on timing (docs/search.md)
    _same_search(plain, forked, counts=("tested", "candidates", "errors"))


def test_memo_counters_in_history(tmp_path):
    from beyond_grid.engines import engine_factory
    from synth.record import Recorder
    from synth.search import Search, SearchConfig
    spec = parse_spec(_small("ButtonCheese", 200), "buttoncheese.yaml")
    rec = Recorder(str(tmp_path), quiet=True)
    cfg = SearchConfig(max_size=8, min_size=1, seeds=2, workers=0, heldout=False, memo_mb=64.0)
    res = Search(spec, cfg, rec, engine_factory("pybullet")).run()
    rec.finish(res, None, picture=False)
    import json
    end = [json.loads(x) for x in (tmp_path / "history.jsonl").read_text().splitlines()][-1]
    assert end["memo_hit_rate"] is not None and 0.0 <= end["memo_hit_rate"] <= 1.0
    assert end["frames_simulated"] <= end["frames"]
    assert end["calls_checked_per_test"] > 0
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert summ["counters"]["memo_hits"] >= 1
    assert not math.isnan(float(end["frames_simulated_per_test"]))


def test_memo_long_episodes_cross_blocks_and_checkpoints():
    """Checks across every block (up to 1024 calls each) of 2600-call
    trajectories, and divergences hundreds of calls (several checkpoints)
    in, against plain rollouts."""
    from beyond_grid.memo import CHECKPOINT
    g = _game("ButtonCheese")
    frames = 2600
    memo = TrajectoryMemo(g, 512.0, frames=frames)
    ref = g.spec.policies["reference"]
    programs = [ref, f"(if (< constant constant) (goto cheese) {ref})",
                "(if (== none cheese) (goto button) (goto cheese))",
                f"(if (< (distance self button) 0.05) (goto cheese) {ref})",
                f"(if (< (distance self cheese) 0.05) (go (dir self)) {ref})",
                f"(if (< (distance self cheese) 0.04) (go (dir self)) {ref})",     # follows the branch above
                "(if (== none cheese) (goto button) (if n (goto cheese) (goto cheese)))"]
    late = hits = 0
    for text in programs:
        pol = g.compile(text)
        for seed in g.spec.seeds[:2]:
            got = memo.run(seed, pol)
            plain = g.episode(seed, pol, frames=frames).run()
            assert got is not None and _bits(got.score) == _bits(plain), text
            late += got.checked > 5 * CHECKPOINT and got.simulated > 0
            hits += got.hit and got.checked >= frames
    assert late >= 1 and hits >= 2
    g.close()
