"""Each game's reference policy beats its trivial baseline, and both still
score exactly what the game's rules page records, seed by seed."""
import pytest

from beyond_grid.game import Game
from beyond_grid.registry import game_names, load_game_spec
from experiments.game_docs import recorded_scores

GAMES = game_names()


@pytest.mark.parametrize("name", GAMES)
def test_reference_beats_trivial_and_matches_its_page(name):
    game = Game(load_game_spec(name))
    recorded = recorded_scores(name)
    ref = game.evaluate(game.spec.reference)
    triv = game.evaluate(game.spec.trivial)
    assert ref["scores"] == recorded["reference"], "rerun experiments/game_docs.py and check why"
    assert triv["scores"] == recorded["trivial"]
    assert ref["min"] > triv["min"]
    assert ref["mean"] >= 2 * triv["mean"] or ref["mean"] - triv["mean"] >= 5


@pytest.mark.parametrize("name", GAMES)
def test_short_rollouts_repeat_in_any_order(name):
    """Interleaved episodes of two policies on two seeds, replayed in another
    order on the same Game and on a fresh one: the same scores."""
    def short(game, policy, seed):
        ep = game.episode(seed, policy)
        ep.frames_limit = 400
        return ep.run()

    game = Game(load_game_spec(name))
    ref, triv = game.compile(game.spec.reference), game.compile(game.spec.trivial)
    first = [short(game, ref, 1), short(game, triv, 2), short(game, ref, 2)]
    again = Game(load_game_spec(name))
    assert [short(again, ref, 2), short(game, ref, 1), short(again, triv, 2)] == [first[2], first[0], first[1]]
