"""Bottom-up policy search (paper section 5.1): a typed enumerator over the
DSL's grammar, antipatterns as data, a static filter, an evaluator with the
minimum over seeds and early termination, worker pools (forked processes or
Ray), and the search loop behind `beyond-grid search`. docs/search.md."""
from synth.antipatterns import ANTIPATTERNS
from synth.enumerate import Enumerator, Grammar, count_expressions
from synth.evaluate import Evaluator, Rollout, RolloutResult, SeedOrder
from synth.filter import StaticFilter
from synth.patterns import AntipatternSet, Schema
from synth.search import SearchConfig, SearchResult, search

__all__ = [
    "ANTIPATTERNS", "AntipatternSet", "Enumerator", "Evaluator", "Grammar", "Rollout", "RolloutResult",
    "Schema", "SearchConfig", "SearchResult", "SeedOrder", "StaticFilter", "count_expressions", "search",
]
