"""Fuzzing with hypothesis (bounded: a few seconds each): the DSL's parser,
type checker and compiler on random bytes and on near-valid programs (valid
ones with tokens deleted, duplicated, swapped or replaced), and the spec
loader on mutated game specs (keys dropped, values of another type, scripts
corrupted). Only the project's own errors may escape: dsl.DslError and
beyond_grid.specio.SpecError. tests/fuzz_atheris.py is the coverage-guided
counterpart (tests/test_fuzz_atheris.py runs it briefly)."""
from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from beyond_grid.registry import game_names, load_game_spec
from beyond_grid.spec import parse_spec
from beyond_grid.specio import SpecError
from dsl import DslError, parse
from dsl.grammar import RULES

ROOT = Path(__file__).resolve().parents[1]
SPECS = sorted((ROOT / "game_specs").glob("*.yaml"))
FUZZ = settings(max_examples=150, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

_TOKEN = re.compile(r'\(|\)|"[^"]*"|[^\s()]+')


GAMES = ("MouseCats", "Football", "Lawnmower", "ButtonCheeseCats", "Dodgeball")


def _policies(name: str) -> list[str]:
    """A game's player policies (the ones that compile against its player)."""
    pol = load_game_spec(name).policies
    out = [pol[k] for k in ("original", "reference", "trivial") if isinstance(pol.get(k), str)]
    out += [p for p in pol.get("original_alternatives") or () if isinstance(p, str)]
    return sorted(set(out))


def _scripts() -> list[str]:
    return sorted({str(t.script) for n in game_names() for t in load_game_spec(n).templates
                   if t.script is not None})


POLICIES = {name: _policies(name) for name in GAMES}
PROGRAMS = sorted({p for ps in POLICIES.values() for p in ps} | set(_scripts()))
WORDS = sorted({r.name for r in RULES} | {"(", ")", "#0", "#1", "#7", "self", "none", "cat", "Cat", "1.5",
                                          "-3", "1e400", "nan", '"E"', '"', "?", "?:vector", "?:bogus"})


def tokens(text: str) -> list[str]:
    return _TOKEN.findall(text)


def _span(toks: list[str], i: int) -> int:
    """The end (exclusive) of the subexpression starting at token i."""
    if toks[i] != "(":
        return i + 1
    depth = 0
    for j in range(i, len(toks)):
        depth += {"(": 1, ")": -1}.get(toks[j], 0)
        if depth == 0:
            return j + 1
    return len(toks)


def mutate(draw, toks: list[str], words=None) -> list[str]:
    words = words or WORDS
    for _ in range(draw(st.integers(1, 3))):
        if not toks:
            break
        i = draw(st.integers(0, len(toks) - 1))
        how = draw(st.sampled_from(["delete", "duplicate", "swap", "replace", "insert",
                                    "subtree", "subtree", "subtree"]))
        if how == "subtree":
            # a subexpression replaced by another of the same program: parens stay balanced
            if toks[i] == ")":
                continue
            j = draw(st.integers(0, len(toks) - 1))
            if toks[j] == ")":
                continue
            toks = toks[:i] + toks[j:_span(toks, j)] + toks[_span(toks, i):]
        elif how == "delete":
            del toks[i]
        elif how == "duplicate":
            toks.insert(i, toks[i])
        elif how == "swap":
            j = draw(st.integers(0, len(toks) - 1))
            toks[i], toks[j] = toks[j], toks[i]
        elif how == "replace":
            toks[i] = draw(st.sampled_from(words))
        else:
            toks.insert(i, draw(st.sampled_from(words)))
    return toks


@st.composite
def near_valid(draw, game: str | None = None):
    """(game, program): one of the game's policies (or any program) mutated."""
    game = game or draw(st.sampled_from(GAMES))
    source = draw(st.sampled_from(POLICIES[game] if draw(st.integers(0, 4)) else PROGRAMS))
    toks = tokens(source)
    own = sorted({t for t in toks if t not in "()"})       # its own words: more mutants type-check
    toks = mutate(draw, toks, own + WORDS if draw(st.booleans()) else own)
    return game, " ".join(toks)



@pytest.fixture(scope="module")
def games():
    from beyond_grid.engine import Game
    return {n: Game(load_game_spec(n)) for n in GAMES}


@FUZZ
@given(st.binary(max_size=300))
def test_parse_random_bytes(data):
    try:
        parse(data.decode("utf-8", errors="replace"), origin="fuzz")
    except DslError as err:
        assert "\n" not in err.one_line()


@FUZZ
@given(st.text(alphabet=st.sampled_from(list('()#0123456789.-e "E?:;\n\tabcdefghilmnorstuvwxyz')), max_size=200))
def test_parse_random_text(text):
    try:
        parse(text, origin="fuzz")
    except DslError:
        pass


@FUZZ
@given(near_valid())
def test_parse_check_compile_near_valid_programs(games, case):
    name, text = case
    try:
        games[name].compile(text, origin="fuzz")
    except DslError as err:
        assert "\n" not in err.one_line()


@settings(FUZZ, max_examples=40)
@given(near_valid())
def test_near_valid_programs_that_compile_also_run(games, case):
    name, text = case
    game = games[name]
    try:
        policy = game.compile(text, origin="fuzz")
    except DslError:
        return
    ep = game.episode(game.spec.seeds[0], policy)
    for _ in range(20):
        if ep.done:
            break
        ep.step()


# --- specs ----------------------------------------------------------------------------

SOURCES = {p.name: p.read_text() for p in SPECS}
TREES = {name: yaml.safe_load(text) for name, text in SOURCES.items()}
ODD = [None, 0, -1, 1e9, 2.5, True, "", "x", "(go", "(go (dir self))", [], [1, 2], {}, {"a": 1}, [[0]]]


def _paths(tree, prefix=()):
    yield prefix
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _paths(v, prefix + (i,))


def _get(tree, path):
    for k in path:
        tree = tree[k]
    return tree


@st.composite
def mutated_spec(draw):
    name = draw(st.sampled_from(sorted(TREES)))
    tree = copy.deepcopy(TREES[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(tree) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _get(tree, path[:-1]), path[-1]
        how = draw(st.sampled_from(["drop", "retype", "corrupt", "rename"]))
        if how == "drop":
            del parent[key]
        elif how == "retype":
            parent[key] = copy.deepcopy(draw(st.sampled_from(ODD)))
        elif how == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["bogus", "policy", "speed", "shape", "sensors", "let"]))] = parent.pop(key)
        elif how == "corrupt" and isinstance(parent[key], str):
            toks = tokens(parent[key])
            if toks:
                i = draw(st.integers(0, len(toks) - 1))
                op = draw(st.sampled_from(["delete", "duplicate", "replace"]))
                if op == "delete":
                    del toks[i]
                elif op == "duplicate":
                    toks.insert(i, toks[i])
                else:
                    toks[i] = draw(st.sampled_from(WORDS))
                parent[key] = " ".join(toks)
    return name, yaml.safe_dump(tree, sort_keys=False)


@FUZZ
@given(mutated_spec())
def test_mutated_specs_give_only_spec_errors(case):
    name, text = case
    try:
        parse_spec(text, name)
    except SpecError as err:
        assert "\n" not in str(err) and str(err).startswith(name)


@settings(FUZZ, max_examples=100)
@given(st.sampled_from(sorted(SOURCES)), st.data())
def test_corrupted_spec_text_gives_only_spec_errors(name, data):
    text = SOURCES[name]
    i = data.draw(st.integers(0, len(text) - 1))
    j = data.draw(st.integers(i, min(len(text), i + 40)))
    junk = data.draw(st.text(alphabet=st.sampled_from(list("{}[]:-&*!|>'\"#\n\t ()x0")), max_size=12))
    try:
        parse_spec(text[:i] + junk + text[j:], name)
    except SpecError as err:
        assert "\n" not in str(err)
