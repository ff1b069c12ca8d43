"""The native engine (load_game(name, engine="native")) against the
reference (engine="pybullet"), bit for bit, on every game: the same score,
the same frame count and the same final state for the named policies
(reference, original, trivial) and candidates from the search's
enumerator (plus random programs in the slow tier), on the first seeds;
and, on a sample, the same state after every frame (its hash), stepping
both one frame at a time."""
from __future__ import annotations

import functools
import hashlib
import struct

import numpy as np
import pytest

import dsl
from beyond_grid.engine import Episode, Game
from beyond_grid.engines import ENGINES, load_game
from beyond_grid.native.game import NativeEpisode, NativeGame, ensure_compiled
from beyond_grid.native.state import encode_storage
from beyond_grid.protocol import EpisodeHandle, GameEngine
from beyond_grid.registry import game_names
from dsl.types import Type
from synth.counts import sample_candidates
from tests.programs import ProgramGen

GAMES = tuple(game_names())
NAMED = ("reference", "original", "trivial")


def _bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def state_hash(game, s) -> str:
    """Everything a state's future depends on, frame count and score
    included (floats by their bits, storage encoded)."""
    n = s.n
    h = hashlib.sha256()
    for part in (s._f[:, :n], s._i[:, :n], s.alive[:n], s.contact[:n, :n], s.surface,
                 encode_storage(game, s)[:n]):
        h.update(np.ascontiguousarray(part).tobytes())
    h.update(repr((s.frame, n, _bits(s.score), s.rng.state, s.rng.inc, list(s.pending))).encode())
    return h.hexdigest()


@functools.cache
def games(name: str):
    """(the reference, the native) builds of the game."""
    ensure_compiled(announce=False)
    ref, nat = load_game(name, engine="pybullet"), load_game(name, engine="native")
    assert type(ref) is Game and type(nat) is NativeGame
    return ref, nat


def policies(spec, n_candidates: int, n_random: int = 0) -> list[str]:
    out = []
    for name in NAMED:
        try:
            text = spec.named_policy(name)
        except Exception:
            continue
        if text:
            out.append(text)
    if n_candidates:
        out += [dsl.to_text(c) for c in sample_candidates(spec, n_candidates, 2000)]
    if n_random:
        gen = ProgramGen(11, spec.player_template.env(effects=False), max_depth=4)
        out += [dsl.to_text(gen.gen(Type.ACTION, 0, ())) for _ in range(n_random)]
    return out


def compare(name: str, n_candidates: int, seeds: int, frames: int | None, n_random: int = 0):
    ref, nat = games(name)
    bad = []
    runs = 0
    for text in policies(ref.spec, n_candidates, n_random):
        pr, pn = ref.compile(text), nat.compile(text)
        for seed in ref.spec.seeds[:seeds]:
            a, b = ref.episode(seed, pr, frames=frames), nat.episode(seed, pn, frames=frames)
            assert type(a) is Episode and isinstance(b, NativeEpisode)
            with np.errstate(all="ignore"):
                sa, sb = a.run(), b.run()
            runs += 1
            if _bits(sa) != _bits(sb) or a.frame != b.frame or a.done != b.done or \
                    state_hash(ref, a.state) != state_hash(nat, b.state):
                bad.append(f"{name} seed {seed} {text}: reference {sa} at {a.frame}, native {sb} at {b.frame}")
    return runs, bad


@pytest.mark.parametrize("name", GAMES)
def test_native_scores_and_states_are_the_references(name):
    runs, bad = compare(name, 50, 2, 900)
    assert not bad, f"{len(bad)} of {runs} differ:\n" + "\n".join(bad[:5])
    assert runs >= 2 * 50


@pytest.mark.parametrize("name", GAMES)
def test_native_whole_episodes_of_the_named_policies(name):
    runs, bad = compare(name, 0, 2, None)
    assert not bad, "\n".join(bad[:5])


@pytest.mark.parametrize("name", ("MouseCats", "Football", "Hide", "ProtectTheChild", "Seek"))
def test_native_state_after_every_frame(name):
    """Stepping both engines a frame at a time (and reading the state
    between frames, which the native episode writes back and rebuilds)."""
    ref, nat = games(name)
    for text in policies(ref.spec, 3)[:5]:
        a = ref.episode(ref.spec.seeds[0], ref.compile(text), frames=400)
        b = nat.episode(ref.spec.seeds[0], nat.compile(text), frames=400)
        while not a.done:
            ra, rb = a.step(), b.step()
            assert _bits(ra) == _bits(rb) and a.done == b.done
            assert state_hash(ref, a.state) == state_hash(nat, b.state), (name, text, a.frame)


def test_native_copies_branch_and_stop_functions_see_every_frame():
    ref, nat = games("MouseCheeseCats")
    pol = nat.spec.named_policy("reference")
    seed = nat.spec.seeds[0]
    b = nat.episode(seed, pol)
    b.run(stop=200)
    c = b.copy()
    whole = nat.episode(seed, pol).run()
    assert c.run() == whole                                 # a copy goes on as the original would
    assert b.frame == 200
    assert b.run() == whole                                 # and the original is untouched by it
    seen = []
    d = nat.episode(seed, pol)
    d.run(stop=lambda ep: seen.append(ep.frame) or ep.frame >= 50)
    assert seen == list(range(1, 51))


def test_a_handed_out_state_is_the_episode_s_frame_included():
    """Reading `state` hands the frames over to a State the caller may
    change, its frame too, in both engines alike."""
    for game in games("Chase"):
        ep = game.episode(game.spec.seeds[0], game.spec.named_policy("reference"), frames=40)
        ep.run(stop=10)
        st = ep.state
        assert ep.frame == 10 == st.frame
        st.frame = 30
        assert ep.frame == 30 and ep.state.frame == 30 and not ep.done
        ep.run()
        assert ep.frame == 40 and ep.done


def test_the_native_engine_is_behind_the_seam():
    assert "native" in ENGINES
    ref, nat = games("Chase")
    assert isinstance(nat, NativeGame) and isinstance(nat, GameEngine)
    ep = nat.episode(nat.spec.seeds[0], nat.spec.named_policy("reference"))
    assert isinstance(ep, EpisodeHandle)
    assert nat.memo() is None                      # the memo stays the reference's
    traced = nat.episode(nat.spec.seeds[0], nat.spec.named_policy("reference"), trace=lambda rec: None)
    assert not isinstance(traced, NativeEpisode)    # tracing takes the reference path: the same results


@pytest.mark.slow
@pytest.mark.parametrize("name", GAMES)
def test_native_scores_are_the_references_exhaustive(name):
    runs, bad = compare(name, 20, 4, 1200, n_random=10)
    assert not bad, f"{len(bad)} of {runs} differ:\n" + "\n".join(bad[:5])
