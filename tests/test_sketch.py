"""Sketch search (synth.sketch): holes typed by position, one fragment for every
occurrence, #0 under a binder, sketch-local antipatterns, the best completed
policy per fragment size (cumulative), scored as the game scores it."""
from __future__ import annotations

import json

import pytest

from beyond_grid.engine import Game
from beyond_grid.engines import game_from_source
from beyond_grid.registry import load_game_spec
from beyond_grid_cli.main import main
from dsl.grammar import HOLE
from dsl.syntax import Node, parse
from dsl.types import Type
from synth.search import SearchConfig
from synth.sketch import DEFAULT_MAX_SIZE, SketchError, fill, parse_sketch, sketch, sketch_search

GAME = "ButtonCheese"
ROOT = "(if (< constant (distance self cheese)) HOLE (goto cheese))"
BINDER = ("(if n (go (maxDirection (raydist HOLE))) "
          "(if (< constant (distance self cheese)) (goto button) (goto cheese)))")
TWICE = "(if HOLE (goto button) (if HOLE (goto cheese) (goto button)))"


@pytest.fixture(scope="module")
def spec():
    return load_game_spec(GAME)


@pytest.fixture(scope="module")
def game(spec):
    return Game(spec)


def stream(spec, text, max_size, antipatterns=()):
    s = sketch_search(spec, text, SearchConfig(max_size=max_size, seeds=2, workers=0), antipatterns,
                      None, game_from_source)
    return s, [(p, n) for _, p, n in s._stream()]


def hole_fills(sk: Node, program: Node) -> list[Node]:
    """What stands at each of the sketch's holes in `program`."""
    if sk.op == HOLE:
        return [program]
    assert sk.op == program.op and len(sk.args) == len(program.args)
    out = []
    for a, b in zip(sk.args, program.args):
        out += hole_fills(a, b)
    return out


@pytest.mark.parametrize("text, t, binder", [
    (ROOT, Type.ACTION, False),
    ("(if (< constant (distance self cheese)) SUB (goto cheese))", Type.ACTION, False),
    ("(if HOLE (goto button) (goto cheese))", Type.BOOL, False),
    ("(go HOLE:vector)", Type.VECTOR, False),
    ("(go (maxDirection HOLE))", Type.FLOAT, True),
    (BINDER, Type.VECTOR, True),
    (TWICE, Type.BOOL, False),
    ("HOLE", Type.ACTION, False),
])
def test_hole_type_from_position(spec, text, t, binder):
    sk = parse_sketch(text, spec)
    assert sk.type is t and sk.binder is binder
    assert sk.holes == text.count("HOLE") + text.count("SUB")


@pytest.mark.parametrize("text, words", [
    ("(goto cheese)", "needs a hole"),
    ("(if HOLE HOLE (goto cheese))", "no hole type fits"),
    ("(if HOLE:bool HOLE:action (goto cheese))", "one type"),
    ("(go (reward HOLE))", "effect"),
])
def test_bad_sketches_one_line(spec, text, words):
    with pytest.raises(Exception) as err:
        parse_sketch(text, spec)
    msg = err.value.one_line() if hasattr(err.value, "one_line") else str(err.value)
    assert words in msg and "\n" not in msg


def test_the_fragment_bound_defaults_to_the_originals(spec):
    """No max_size: fragments up to the original's default 10, not the game's plain bound."""
    assert spec.search["max_length"] != DEFAULT_MAX_SIZE
    s = sketch_search(spec, ROOT,
                      SearchConfig(seeds=2, workers=0, max_candidates=1), (), None, game_from_source)
    assert s.grammar.max_length == s.store.max_length == s.cfg.max_size == DEFAULT_MAX_SIZE
    assert not s.cfg.baseline and not s.cfg.heldout


def test_every_occurrence_gets_the_same_fragment(spec):
    s, got = stream(spec, TWICE, 4)
    assert got
    for program, n in got:
        fills = hole_fills(s.source.sk.node, parse(program))
        assert len(fills) == 2 and fills[0] == fills[1] and fills[0].size == n
        assert fill(s.source.sk.node, fills[0]) == parse(program)


def test_hash0_only_under_a_binder(spec, game):
    s, got = stream(spec, BINDER, 3)
    frags = [hole_fills(s.source.sk.node, parse(p))[0] for p, _ in got]
    assert parse("#0") in frags
    # every completion the DSL accepts: maxDirection's body depends on #0
    assert s.filter.counts.get("ill-typed", 0) > 0
    s, free = stream(spec, "(if (< constant (distance self cheese)) (go HOLE:vector) (goto button))", 3)
    assert free and any("(maxDirection" in p for p, _ in free)    # #0 bound inside the fragment
    for p, _ in free:
        game.compile(p)                    # no unbound #0 anywhere
    assert s.filter.counts["free-var"] > 0          # #0 itself, (left #0), ... were dropped


def test_local_antipatterns_prune_the_fragment_only(spec):
    _, plain = stream(spec, ROOT, 4)
    assert any("(goto button)" in p.replace("(goto cheese))", "") for p, _ in plain)
    s, pruned = stream(spec, ROOT, 4, ["(goto button)", "(left (to #0))"])
    assert s.matcher.counts["pattern (goto button)"] == 1
    assert [p for p, _ in pruned] == [p for p, _ in plain if "(goto button)" not in p]
    # the fixed part may contain what a local pattern forbids
    _, kept = stream(spec, BINDER, 2, ["(goto button)"])
    assert kept and all("(goto button)" in p for p, _ in kept)
    with pytest.raises(SketchError):
        stream(spec, ROOT, 3, ["(nothing here)"])


def test_best_per_size_is_cumulative_and_the_games_scores(spec, game):
    cfg = SearchConfig(max_size=4, seeds=3, workers=0)
    res = sketch(spec, ROOT, cfg, game_factory=game_from_source)
    _, got = stream(spec, ROOT, 4)
    seeds = list(spec.seeds)[:3]
    direct = []
    for program, n in got:
        scores = [game.play(program, s) for s in seeds]
        direct.append((program, n, min(scores), scores))
    assert res.tested == len(got)
    assert [r["size"] for r in res.by_size] == list(range(2, 5))
    for row in res.by_size:
        best = None
        for d in direct:                # the earlier wins ties
            if d[1] <= row["size"] and (best is None or d[2] > best[2]):
                best = d
        assert row["policy"] == best[0] and row["score"] == best[2]
        assert row["fragment_size"] <= row["size"]
        assert parse(row["policy"]) == fill(parse_sketch(ROOT, spec).node, parse(row["fragment"]))
        assert [row["scores"][str(s)] for s in seeds] == best[3]
    scores = [r["score"] for r in res.by_size]
    assert scores == sorted(scores)


def test_cli_sketch_writes_like_a_search(tmp_path, capsys):
    out = tmp_path / "sk"
    rc = main(["sketch", GAME, ROOT, "--max-size", "2", "--seeds", "2", "--out", str(out), "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "HOLE = (goto button) (size 2)" in text
    assert (out / "best.dsl").read_text().strip() == (
        "(if (< constant (distance self cheese)) (goto button) (goto cheese))")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["by_size"][-1]["fragment"] == "(goto button)" and summary["tested"] == 1
    events = [json.loads(line)["event"] for line in (out / "history.jsonl").read_text().splitlines()]
    assert events[0] == "start" and events[-1] == "end" and "best" in events


def test_cli_sketch_bad_input_is_one_line(capsys):
    assert main(["sketch", GAME, "(goto cheese)"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert main(["sketch", GAME, ROOT, "--antipattern", "(nope"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


class _CtrlC:
    """on_record raising KeyboardInterrupt (a Ctrl-C) at the n-th new best."""

    def __init__(self, n):
        self.n, self.seen = n, 0

    def __call__(self, rec):
        if rec["event"] == "best":
            self.seen += 1
            if self.seen == self.n:
                raise KeyboardInterrupt


def _outcome(res):
    return ([(r["size"], r["policy"], r["score"]) for r in res.by_size], res.tested)


def test_an_interrupted_sketch_search_resumes_to_the_same_result(spec, tmp_path):
    from synth.search import ResumeError, load_state
    cfg = SearchConfig(max_size=5, seeds=2, workers=0)
    whole = sketch_search(spec, BINDER, cfg, (), None, game_from_source).run()
    cp = tmp_path / "state.json"
    first = sketch_search(spec, BINDER, cfg, (), _CtrlC(2), game_from_source, checkpoint=cp).run()
    assert first.stopped == "interrupted"
    state = load_state(cp)
    assert 0 < state["settled"] < whole.tested and state["sketch"]
    res = sketch_search(spec, BINDER, cfg, (), None, game_from_source, checkpoint=cp, resume=state).run()
    assert _outcome(res) == _outcome(whole)
    with pytest.raises(ResumeError, match="sketch"):
        sketch_search(spec, TWICE, cfg, (), None, game_from_source, checkpoint=cp, resume=load_state(cp))
