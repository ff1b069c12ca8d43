"""Bottom-up policy search, as the original's (mxgmn/BeyondTheGrid Store.cs,
Search.cs, ExpressionIsGood.cs): the game's search grammar, enumeration by
size with antipatterns as data, whole-policy filters, scoring by the minimum
over seeds with hardest seeds first and early termination, worker pools
(forked processes or Ray; a dead worker is replaced), records and
checkpoints (resume). docs/search.md.

synth imports no engine: the caller gives a spec and a game factory that
satisfy synth.protocol (the CLI gives beyond_grid.engines.game_from_source).

    from synth.search import SearchConfig, search
    from synth.counts import counts
"""
