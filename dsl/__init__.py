"""The policy language: S-expression syntax, types, grammar as data, type
checker, compiler to fast Python, pretty printer (paper section 4)."""
from dsl.compiler import CompiledPolicy, compile_node, compile_program
from dsl.errors import DslError
from dsl.grammar import RULES, Rule
from dsl.perception import Action, Perception, decide
from dsl.signature import Signature
from dsl.syntax import Node, hole, parse, pretty, size, to_text
from dsl.typecheck import holes, typecheck
from dsl.types import Type

__all__ = [
    "Action", "CompiledPolicy", "DslError", "Node", "Perception", "RULES", "Rule",
    "Signature", "Type", "compile_node", "compile_program", "decide", "hole", "holes",
    "parse", "pretty", "size", "to_text", "typecheck",
]
