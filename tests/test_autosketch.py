"""Auto sketching (synth.autosketch, `beyond-grid sketch GAME --auto`): holes
punched into the best programs so far, each searched bottom-up, one budget,
one stream; deterministic under count bounds."""
from __future__ import annotations

import json

import pytest

from beyond_grid.engine import Game
from beyond_grid.engines import game_from_source
from beyond_grid.registry import load_game_spec
from beyond_grid_cli.main import main
from dsl.syntax import parse, to_text
from synth.autosketch import AutoConfig, auto_sketch_search, punch, sketches_of
from synth.grammar import search_grammar
from synth.search import SearchConfig
from synth.sketch import _env, fill, fragment_of, parse_sketch

GAME = "ButtonCheese"
POLICY = "(if (< constant (distance self cheese)) (goto button) (goto cheese))"
AUTO = dict(plain_candidates=8, hole_sizes=(2, 3), max_sketches=5, sketch_candidates=12)


@pytest.fixture(scope="module")
def spec():
    return load_game_spec(GAME)


def run(spec, **kw):
    recs: list[dict] = []
    s = auto_sketch_search(spec, SearchConfig(seeds=2, workers=0, heldout=False), AutoConfig(**{**AUTO, **kw}),
                   recs.append, game_from_source)
    return s.run(), recs


@pytest.fixture(scope="module")
def first(spec):
    return run(spec)


def test_no_fragment_is_a_constant_condition(spec):
    # a bool hole filled with true or false would leave a dead branch in the program
    from synth.autosketch import CONSTANT_CONDITIONS
    from synth.sketch import sketch_search
    sk = "(if HOLE:bool (goto button) (goto cheese))"
    cfg = SearchConfig(seeds=1, workers=0, heldout=False, max_size=1)
    free = sketch_search(spec, sk, cfg, (), None, game_from_source).run()
    kept = sketch_search(spec, sk, cfg, CONSTANT_CONDITIONS, None, game_from_source).run()
    assert kept.tested == free.tested - 2 >= 1          # n alone; without the rule also true and false
    assert all(r["fragment"] not in ("true", "false") for r in kept.by_size)


def test_sketches_are_typed_holes_at_every_subterm_then_branches(spec):
    node = parse(POLICY)
    types = frozenset(search_grammar(spec).types)
    got = sketches_of(node, _env(spec), types, others=["(goto button)"])
    assert got[0] == "(if HOLE:bool (goto button) (goto cheese))"          # nearest the root first
    assert "(if (< constant (distance self cheese)) HOLE:action (goto cheese))" in got
    assert "(if (< constant (distance self HOLE:object)) (goto button) (goto cheese))" in got
    assert got[-2:] == [f"(if HOLE:bool {POLICY} (goto button))", f"(if HOLE:bool (goto button) {POLICY})"]
    assert POLICY not in got and len(got) == len(set(got))
    # every sketch is one the sketch search takes, and the removed subterm fills it back
    for text in got[:-2]:
        sk = parse_sketch(text, spec)
        assert sk.holes == 1 and text.count("HOLE:" + str(sk.type)) == 1
        frag = fragment_of(sk.node, node)
        assert frag is not None and to_text(fill(sk.node, frag)) == POLICY
        assert to_text(punch(node, next(n for n in node.walk() if n == frag), sk.node)) != POLICY


def test_deterministic_under_count_bounds(spec, first):
    a, _ = first
    b, _ = run(spec)
    assert (a.best.program, a.best.score, a.tested) == (b.best.program, b.best.score, b.tested)
    assert [s["sketch"] for s in a.sketches] == [s["sketch"] for s in b.sketches]
    assert [(d.program, d.tests) for d in a.discoveries] == [(d.program, d.tests) for d in b.discoveries]


def test_phases_records_and_the_best(spec, first):
    res, recs = first
    assert res.stopped == "sketches" and len(res.sketches) == AUTO["max_sketches"]
    # the reference policy first, then 8 plain candidates, then the sketches
    assert res.plain_tested == 1 + AUTO["plain_candidates"]
    assert res.sketches[0]["first"] == res.plain_tested
    # a sketch may bring nothing new (every fragment already scored or pruned), not more than its cap
    assert all(0 <= s["candidates"] <= AUTO["sketch_candidates"] for s in res.sketches)
    assert sum(s["candidates"] > 0 for s in res.sketches) >= 2
    assert res.tested == res.plain_tested + sum(s["candidates"] for s in res.sketches)
    events = [r["event"] for r in recs]
    assert events[0] == "start" and events[-1] == "end" and events.count("sketch") == AUTO["max_sketches"]
    assert events.index("phase") < events.index("sketch")
    # a sketch is punched into the best program there is when its turn comes
    sk = next(r for r in recs if r["event"] == "sketch")
    assert sk["parent"] == sk["best_program"] and sk["bound"] == 2
    # the best beats the reference and the baseline and is what the game scores
    game = Game(spec)
    pol = game.compile(res.best.program)
    seeds = list(spec.seeds[:2])
    assert [res.best.scores[str(s)] for s in seeds] == [float(game.episode(s, pol).run()) for s in seeds]
    ref = game.compile(spec.policies["reference"])
    assert res.best.score >= min(float(game.episode(s, ref).run()) for s in seeds)
    assert res.best.score >= res.baseline.score
    assert res.best.source.startswith("sketch ") or res.best.source in ("reference", "search")
    bests = [r for r in recs if r["event"] == "best"]
    assert bests[-1]["best_program"] == res.best.program and bests[-1]["via"] == res.best.source


def test_a_sketch_finds_what_the_plain_search_did_not(spec):
    # without the reference policy (it scores 18 on these two seeds, beyond this budget), from the
    # plain search's best, (go (- (to cheese) (from button))) (5): (if (== none cheese) ...) scores 9
    res, _ = run(spec, reference=False, hole_sizes=(4,), max_sketches=12, sketch_candidates=100)
    plain = [d for d in res.discoveries if d.index < res.plain_tested]
    assert res.best.index >= res.plain_tested and res.best.score > max(d.score for d in plain)


def test_cli_writes_a_searchs_output(tmp_path, capsys):
    out = tmp_path / "auto"
    rc = main(["sketch", GAME, "--auto", "--seeds", "2", "--workers", "0", "--plain-candidates", "4",
               "--hole-sizes", "2", "--max-sketches", "2", "--sketch-candidates", "6", "--no-heldout",
               "--no-pictures", "--quiet", "--out", str(out)])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    best = summary["best"]
    assert set(best) >= {"program", "score", "scores", "size", "tests"} and len(best["scores"]) == 2
    assert best["score"] == min(best["scores"].values()) and summary["tested"] == summary["counters"]["tested"]
    assert (out / "best.dsl").read_text().strip() == best["program"]
    hist = [json.loads(line) for line in (out / "history.jsonl").read_text().splitlines()]
    assert hist[0]["event"] == "start" and hist[-1]["event"] == "end"
    assert "auto sketch stopped (sketches)" in capsys.readouterr().out


@pytest.mark.parametrize("argv, part", [
    (["sketch", GAME], "give a SKETCH"),
    (["sketch", GAME, "(go HOLE)", "--auto"], "drop the SKETCH"),
    (["sketch", GAME, "--auto", "--hole-sizes", "4,x"], "--hole-sizes"),
    (["sketch", GAME, "--auto", "--plain-fraction", "1.5"], "--plain-fraction"),
    (["sketch", GAME, "--auto", "--resume"], "--resume"),
])
def test_cli_errors_are_one_line(argv, part, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and part in err[0]
