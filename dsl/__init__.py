"""The expression language of policies and game scripts (the original's
DSL): S-expression syntax with the original's sugar, the grammar as data,
type checker, compiler to fast Python, printer. docs/dsl.md."""
from dsl.compiler import compile_expr
from dsl.env import Env
from dsl.errors import DslError
from dsl.grammar import RULES, Rule
from dsl.runtime import NONE, PASS, Runtime
from dsl.syntax import Node, hole, parse, pretty, size, to_text
from dsl.typecheck import check, holes
from dsl.types import Type

__all__ = [
    "DslError", "Env", "NONE", "Node", "PASS", "RULES", "Rule", "Runtime", "Type",
    "check", "compile_expr", "hole", "holes", "parse", "pretty", "size", "to_text",
]
