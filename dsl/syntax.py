"""Programs as trees: S-expression parsing (with the original's sugar
desugared, so `size` counts what the original counts), canonical printing,
size."""
from __future__ import annotations

import math
import re

from dsl.errors import DslError
from dsl.grammar import HOLE, KEYWORDS
from dsl.types import Type, parse_type


class Node:
    """One expression: an operator name and its argument expressions.

    Leaves are terminals (`use`, `self`, `constant`, `#0`), numeric literals
    (op = their canonical text, `value` = the float), tile codes (op = '"E"',
    `value` = "E"), sensor/let names and template names. A hole is
    `Node("HOLE", hole=Type.VECTOR)`. Equality and hashing are structural;
    `pos` (line, column in the parsed text) and `sugar` (which surface form
    produced the node, for messages) are not part of either.
    """

    __slots__ = ("op", "args", "hole", "size", "pos", "value", "sugar", "_hash")
    size: int

    def __init__(self, op: str, args: tuple[Node, ...] = (), *,
                 hole: Type | None = None, pos: tuple[int, int] | None = None,
                 value=None, sugar: str | None = None):
        self.op = op
        self.args = args
        self.hole = hole
        self.value = value
        self.sugar = sugar
        n = 1
        for a in args:
            n += a.size
        if op == "=" and args:       # the assigned name is no node (STORE slot)
            n -= 1
        self.size = n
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

    @property
    def is_number(self) -> bool:
        return isinstance(self.value, float)

    @property
    def is_tile_code(self) -> bool:
        return isinstance(self.value, str)


def hole(t: Type) -> Node:
    return Node(HOLE, hole=t)


def number(x: float, pos=None) -> Node:
    """A numeric literal node."""
    x = float(x)
    return Node(number_text(x), pos=pos, value=x)


def tile_code(code: str, pos=None) -> Node:
    return Node(f'"{code}"', pos=pos, value=code)


def number_text(x: float) -> str:
    """Canonical text of a literal: integers without a fraction, else the
    shortest repr (`3`, `-13.8`, `0.001`)."""
    if math.isfinite(x) and x == int(x) and abs(x) < 1e15:
        return str(int(x)) if x != 0 or math.copysign(1, x) > 0 else "-0"
    return repr(x)


def size(node: Node) -> int:
    """The original's expression length: the number of nodes after
    desugaring (`(left)` is 3, `(!= a b)` is 2 + a + b, `(Cat x)` is 3 + x;
    the name `=` assigns does not count)."""
    return node.size


def _atom_text(node: Node) -> str:
    if node.op == HOLE:
        return f"{HOLE}:{node.hole}"
    return node.op


def to_text(node: Node) -> str:
    """Canonical one-line text: `(op arg ...)`, single spaces, desugared."""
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


_TOKEN = re.compile(r'\s+|;[^\n]*|\(|\)|"[^"\n]*"?|[^\s()";]+')
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_SELF_SUGAR = {"dir", "left", "right", "equipped"}
MAX_DEPTH = 60          # deeper programs are refused (the generated code nests parentheses)
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")    # not tab, newline or return


def _tokens(text: str):
    if "\n" not in text:               # one line (every search candidate's text): columns are offsets
        for found in _TOKEN.finditer(text):
            tok = found.group()
            if not tok.isspace() and tok[0] != ";":
                yield tok, 1, found.start() + 1
        yield None, 1, len(text) + 1
        return
    line, col = 1, 1
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        assert m is not None          # the token pattern matches any character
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


def _dir_self(pos) -> Node:
    return Node("dir", (Node("self", pos=pos),), pos=pos, sugar="dir")


def _nest(op: str, args: list[Node], pos) -> Node:
    """(op a b c ...) -> (op a (op b c ...)) for and/or."""
    node = args[-1]
    for a in reversed(args[:-1]):
        node = Node(op, (a, node), pos=pos)
    return node


def parse(text: str, origin: str = "program") -> Node:
    """Parse one expression, desugaring as the original's loader does.
    Whitespace, newlines and `;` comments are free; `(name)` is `name`.

    Raises DslError naming line and column.
    """
    toks = list(_tokens(text))
    i = 0
    depth = 0

    def fail(msg: str, line: int, col: int):
        raise DslError(msg, source=text, line=line, col=col, origin=origin)

    bad = _CONTROL.search(text)     # (a NUL would be read as part of a name, and print as nothing)
    if bad is not None:
        at = bad.start()
        fail(f"a control character (U+{ord(text[at]):04X}) in the program",
             text.count("\n", 0, at) + 1, at - text.rfind("\n", 0, at))

    def atom(tok: str, line: int, col: int) -> Node:
        pos = (line, col)
        if tok == HOLE or tok.startswith(HOLE + ":"):
            _, _, tname = tok.partition(":")
            t = parse_type(tname) if tname else None
            if tok == HOLE:                 # a sketch search reads a bare HOLE before this
                fail(f"a bare {HOLE} is read only by a sketch search (beyond-grid sketch, the tool's "
                     f"sketch); elsewhere a hole is {HOLE}:type, as {HOLE}:vector", line, col)
            if t is None:
                fail(f"a hole needs a type, as in {HOLE}:vector (got '{tok}')", line, col)
            return Node(HOLE, hole=t, pos=pos)
        if tok.startswith('"'):
            if len(tok) < 2 or not tok.endswith('"'):
                fail("unclosed string (expected a closing '\"')", line, col)
            body = tok[1:-1]
            if len(body) != 1:
                fail(f"a tile code is one character in quotes, as in \"E\" (got {tok})", line, col)
            return tile_code(body, pos)
        if _NUMBER.match(tok):
            v = float(tok)
            if not math.isfinite(v):        # 1e400: refused rather than read as infinity (docs/fidelity.md)
                fail(f"the number {tok} is too large", line, col)
            return number(v, pos)
        if tok in _SELF_SUGAR:
            return form(tok, [], pos)
        return Node(tok, pos=pos)

    def form(head: str, args: list[Node], pos) -> Node:
        """Build (head args...), desugaring."""
        n = len(args)
        if head in _SELF_SUGAR and n == 0:
            if head == "dir":
                return _dir_self(pos)
            if head == "equipped":
                return Node("equipped", (Node("self", pos=pos),), pos=pos, sugar="equipped")
            return Node(head, (_dir_self(pos),), pos=pos, sugar=head)
        if head == "!=" and n == 2:
            return Node("not", (Node("==", tuple(args), pos=pos),), pos=pos, sugar="!=")
        if head in ("-=", "+=") and n == 2:
            name = args[0]
            if name.args or name.value is not None or name.op == HOLE:
                fail(f"the first argument of '{head}' must be a variable name", *(name.pos or pos))
            op = head[0]
            value = Node(op, (Node(name.op, pos=name.pos), args[1]), pos=pos)
            return Node("=", (name, value), pos=pos, sugar=head)
        if head in ("and", "or") and n >= 1:
            return args[0] if n == 1 else _nest(head, args, pos)
        if head == "seq" and n == 1:
            return args[0]
        if head == "if" and n >= 4:
            # an else-if chain, built from its end (no recursion: any length)
            m = n - 3 if n % 2 else n - 2
            rest = Node("if", tuple(args[m:]), pos=args[m].pos or pos)
            for j in range(m - 2, 1, -2):
                rest = Node("if", (args[j], args[j + 1], rest), pos=args[j].pos or pos)
            return Node("if", (args[0], args[1], rest), pos=pos)
        if (n == 1 and head not in KEYWORDS and not head.startswith("#")
                and head != HOLE and not _NUMBER.match(head)):
            # (Cat x): a template predicate; the checker verifies the name
            t = Node(head, pos=pos)
            return Node("==", (t, Node("getTemplate", tuple(args), pos=pos)), pos=pos,
                        sugar="template")
        return Node(head, tuple(args), pos=pos)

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
        nonlocal depth
        depth += 1
        if depth > MAX_DEPTH:
            fail(f"the program nests more than {MAX_DEPTH} levels deep", line, col)
        head, hline, hcol = toks[i]
        if head is None:
            fail("unclosed '(' (expected an operator)", line, col)
        if head in "()":
            fail(f"expected an operator name after '(', got '{head}'", hline, hcol)
        if head.startswith(('"', HOLE + ":")) or _NUMBER.match(head) or head == HOLE:
            fail(f"'{head}' cannot be an operator", hline, hcol)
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
        depth -= 1
        if not args:
            if head in _SELF_SUGAR:
                return form(head, [], (line, col))
            return Node(head, pos=(line, col))
        return form(head, args, (line, col))

    if toks[0][0] is None:
        fail("empty program", 1, 1)
    node = expr()
    tok, line, col = toks[i]
    if tok is not None:
        fail(f"unexpected '{tok}' after the end of the program", line, col)
    return node
