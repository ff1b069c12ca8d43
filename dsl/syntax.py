"""Programs as trees: S-expression parsing, canonical printing, size."""
from __future__ import annotations

import re

from dsl.errors import DslError
from dsl.grammar import BY_NAME, HOLE
from dsl.types import Type, parse_type


class Node:
    """One expression: an operator name and its argument expressions.

    Leaves are terminals (`use`, `self`, `2.5`, `#0`), sensor names and
    template names. A hole is `Node("HOLE", hole=Type.VECTOR)`. Equality and
    hashing are structural; `pos` (line, column in the parsed text) is not part
    of either.
    """

    __slots__ = ("op", "args", "hole", "size", "pos", "_hash")

    def __init__(self, op: str, args: tuple["Node", ...] = (), *,
                 hole: Type | None = None, pos: tuple[int, int] | None = None):
        self.op = op
        self.args = args
        self.hole = hole
        self.size = 1 + sum(a.size for a in args)
        self.pos = pos
        self._hash = hash((op, args, hole))

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Node) or self._hash != other._hash:
            return False
        return self.op == other.op and self.hole == other.hole and self.args == other.args

    def __hash__(self) -> int:
        return self._hash

    def __repr__(self) -> str:
        return f"Node({to_text(self)!r})"

    def __str__(self) -> str:
        return to_text(self)

    def walk(self):
        """This node and every node below it, parents first."""
        stack = [self]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(reversed(node.args))


def hole(t: Type) -> Node:
    return Node(HOLE, hole=t)


def size(node: Node) -> int:
    """The paper's expression size: the number of nodes."""
    return node.size


def _atom_text(node: Node) -> str:
    if node.op == HOLE:
        return f"{HOLE}:{node.hole}"
    return node.op


def to_text(node: Node) -> str:
    """Canonical one-line text: `(op arg ...)`, single spaces."""
    if not node.args:
        return _atom_text(node)
    return "(" + " ".join([node.op] + [to_text(a) for a in node.args]) + ")"


def pretty(node: Node, width: int = 72, indent: int = 0) -> str:
    """Multi-line text for reading, in the usual Lisp layout: a form that fits
    in `width` stays on one line; otherwise its first argument follows the
    operator and the others line up under it."""
    flat = to_text(node)
    if not node.args or indent + len(flat) <= width:
        return flat
    col = indent + len(node.op) + 2
    pad = "\n" + " " * col
    parts = [pretty(a, width, col) for a in node.args]
    return "(" + node.op + " " + pad.join(parts) + ")"


_TOKEN = re.compile(r"\s+|;[^\n]*|\(|\)|[^\s()]+")


def _tokens(text: str):
    line, col = 1, 1
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        tok = m.group()
        if not tok.isspace() and not tok.startswith(";"):
            yield tok, line, col
        newlines = tok.count("\n")
        if newlines:
            line += newlines
            col = len(tok) - tok.rfind("\n")
        else:
            col += len(tok)
        pos = m.end()
    yield None, line, col


def parse(text: str, origin: str = "program") -> Node:
    """Parse one S-expression. Whitespace, newlines and `;` comments are free.

    Raises DslError naming line and column.
    """
    toks = list(_tokens(text))
    i = 0

    def fail(msg: str, line: int, col: int):
        raise DslError(msg, source=text, line=line, col=col, origin=origin)

    def atom(tok: str, line: int, col: int) -> Node:
        if tok == HOLE or tok.startswith(HOLE + ":"):
            _, _, tname = tok.partition(":")
            t = parse_type(tname) if tname else None
            if t is None:
                fail(f"a hole needs a type, as in {HOLE}:vector (got '{tok}')", line, col)
            return Node(HOLE, hole=t, pos=(line, col))
        return Node(tok, pos=(line, col))

    def expr() -> Node:
        nonlocal i
        tok, line, col = toks[i]
        if tok is None:
            fail("unexpected end of program (expected an expression)", line, col)
        i += 1
        if tok == ")":
            fail("unexpected ')'", line, col)
        if tok != "(":
            return atom(tok, line, col)
        head, hline, hcol = toks[i]
        if head is None:
            fail("unclosed '(' (expected an operator)", line, col)
        if head in "()":
            fail(f"expected an operator name after '(', got '{head}'", hline, hcol)
        i += 1
        args = []
        while True:
            tok2, l2, c2 = toks[i]
            if tok2 is None:
                fail(f"unclosed '(' opened at {line}:{col} (expected ')')", l2, c2)
            if tok2 == ")":
                i += 1
                break
            args.append(expr())
        if not args:
            rule = BY_NAME.get(head)
            if rule is not None and rule.args:
                fail(rule.arity_error(0), line, col)
            fail(f"'({head})' has no arguments; write '{head}' alone", line, col)
        return Node(head, tuple(args), pos=(line, col))

    if toks[0][0] is None:
        fail("empty program", 1, 1)
    node = expr()
    tok, line, col = toks[i]
    if tok is not None:
        fail(f"unexpected '{tok}' after the end of the program", line, col)
    return node
