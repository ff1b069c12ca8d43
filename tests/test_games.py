"""The 14 ported games: every policy scores exactly what is recorded for it
(tests/data/scores, which the rules pages show), the reference and the original's kept program beat the
trivial baseline, a copied state goes on exactly as the original, and short
rollouts repeat in any order and in a fresh Game."""
import subprocess
import sys

import pytest

from beyond_grid.engines import load_game
from beyond_grid.registry import game_names, load_game_spec
from experiments.game_docs import KINDS, policy_of, recorded_scores

GAMES = game_names()


def beats(a: dict, b: dict) -> bool:
    """a beats b: a higher minimum, or the same minimum and a higher mean."""
    return a["min"] > b["min"] or (a["min"] == b["min"] and a["mean"] > b["mean"])


SAMPLE = 3      # seeds replayed per policy besides each policy's worst (the pages record every seed)


def _summary(scores: list) -> dict:
    return {"min": min(scores), "mean": sum(scores) / len(scores)}


@pytest.mark.slow
@pytest.mark.parametrize("name", GAMES)
def test_policies_match_their_page_and_beat_trivial(name):
    """Every policy replayed on a sample of seeds (the first few and each
    policy's worst: the seeds the minimum comes from) scores what is recorded
    (tests/data/scores); by the recorded scores, the reference and the
    original beat trivial. (`python -m experiments.docs` replays every seed.)"""
    game = load_game(name)
    recorded = recorded_scores(name)
    seeds = list(game.spec.seeds)
    pick = set(range(min(SAMPLE, len(seeds))))
    for k in KINDS:
        assert len(recorded[k]) == len(seeds), f"{k}: {len(recorded[k])} seeds recorded"
        pick.add(min(range(len(seeds)), key=lambda i: recorded[k][i]))
    pick_seeds = [seeds[i] for i in sorted(pick)]
    for k in KINDS:
        got = game.evaluate(policy_of(game.spec, k), pick_seeds)["scores"]
        want = [recorded[k][i] for i in sorted(pick)]
        assert got == want, f"{k}: rerun python -m experiments.docs {name} and check why"
    assert beats(_summary(recorded["reference"]), _summary(recorded["trivial"]))
    assert beats(_summary(recorded["original"]), _summary(recorded["trivial"]))


@pytest.mark.parametrize("name", GAMES)
def test_a_copied_state_goes_on_exactly_as_the_original(name):
    game = load_game(name)
    ep = game.episode(game.spec.seeds[0], policy_of(game.spec, "reference"))
    ep.run(150)
    twin = ep.copy()
    ep.run(450)
    twin.run(450)
    assert twin.score == ep.score and twin.frame == ep.frame
    assert twin.state.same_as(ep.state)


@pytest.mark.parametrize("name", GAMES)
def test_short_rollouts_repeat_in_any_order(name):
    """Interleaved episodes of two policies on two seeds, replayed in another
    order on the same Game and on a fresh one: the same scores."""
    spec = load_game_spec(name)
    s1, s2 = spec.seeds[0], spec.seeds[1]

    def short(game, policy, seed):
        return game.episode(seed, policy, frames=300).run()

    game = load_game(spec)
    ref, triv = game.compile(policy_of(spec, "reference")), game.compile(policy_of(spec, "trivial"))
    first = [short(game, ref, s1), short(game, triv, s2), short(game, ref, s2)]
    again = load_game(name)
    ref2 = again.compile(policy_of(spec, "reference"))
    triv2 = again.compile(policy_of(spec, "trivial"))
    assert [short(again, ref2, s2), short(game, ref, s1), short(again, triv2, s2)] == [first[2], first[0], first[1]]


def test_a_fresh_process_gives_the_same_scores():
    code = ("from beyond_grid.engines import load_game;"
            "from experiments.game_docs import policy_of;"
            "g = load_game('{0}');"
            "print(g.episode(g.spec.seeds[1], policy_of(g.spec, 'reference'), frames=600).run())")
    for name in ("MouseCats", "Dodgeball", "Seek"):
        out = subprocess.run([sys.executable, "-c", code.format(name)], capture_output=True, text=True,
                             check=True).stdout.strip()
        game = load_game(name)
        here = game.episode(game.spec.seeds[1], policy_of(game.spec, "reference"), frames=600).run()
        assert float(out) == here
