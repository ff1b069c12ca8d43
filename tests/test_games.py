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
