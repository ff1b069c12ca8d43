"""Bottom-up policy search, as the original's (mxgmn/BeyondTheGrid Store.cs,
Search.cs, ExpressionIsGood.cs): the game's search grammar, enumeration by
size with antipatterns as data, whole-policy filters, scoring by the minimum
over seeds with hardest seeds first and early termination, worker pools
(forked processes or Ray), records. docs/search.md.

    from synth.search import SearchConfig, search
    from synth.counts import counts
"""
