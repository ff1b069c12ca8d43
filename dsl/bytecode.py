"""Compiling checked expressions to compact bytecode for a native interpreter.

`compile_bytecode(node, env)` type-checks `node` and returns a `Program`:
an int32 code array and a float64 constant array, run by
`beyond_grid.native.vm` (a numba stack machine). The meanings are exactly
`dsl.compiler`'s (the Python-compiled function is the reference, and the
native tests compare the two bit for bit).

Layout: postfix code over ONE float64 value stack. A value takes its
type's width: bool, float, object, template, list and tile 1 slot (bools
0/1, objects and templates their int, `none` -1, lists 0 `all` / 1
`allVisible`, tiles their code point), vector 2 (x, y), action 4 (bnf, use,
vx, vy), void 0. Each instruction is an opcode followed by its operands
(`OPERANDS[op]` of them, ints). Binders `#k` live in a binder array, two
slots per level (`BIND k width`).

Control: `if` is `cond JMPF else; then JMP end; else: ...` (lazy: only the
taken branch runs); `and`/`or` evaluate both sides, as `dsl.compiler`'s
`_and`/`_or`. Loops are instruction pairs around their body, the body
falling through into the closing instruction, which jumps back:

    MD_INIT lvl            ; maxDirection: binder lvl = direction 0 of 32
    <body: a float>
    MD_NEXT lvl body_pc    ; strict > from -1e6; next direction or push max*argmax

    <origin> <list> CP_INIT lvl pure end_pc   ; closest with a predicate
    <predicate: a bool of binder lvl>
    CP_NEXT lvl pred_pc                       ; next candidate or push the best

maxDirection runs one direction at a time in the original's order (0, +d,
-d, ..., +16d): inside a native interpreter a ray costs the same alone as
in a batch (the batch only paid for pybullet's call overhead), so every
body takes the one path, with the strict-> tie rule of `_maxdir_loop`.

    <n> FOR_INIT end_pc ; <body> [POP w] ; FOR_NEXT body_pc   ; for: while c > 0, c -= 1
    <T> FE_INIT lvl end_pc ; <body> [POP w] ; FE_NEXT lvl body_pc
                            ; foreach: the live objects of T when it starts, in index order

Effects write the native state (`beyond_grid.native.state`): `=` is
`STORE slot width` (into me's storage), the others one opcode each over
their arguments, as `dsl.compiler`'s helpers (`_damage`, `_throw`, ...) and
the engine's runtime methods do; `coin`, `uniform` and `randomDirection`
draw from the state's generator. `create` makes the object and then runs
its template's lets as a call: the linked code holds each template's lets
block (`<init> STORE slot width` per let, then RET), the native state
says where (`lets`), and CREATE jumps there with `me` the new object
(binders and loops kept apart), RET pushing the object.

`compile_bytecode` makes one program; `ProgramSet` links many (a game's
every program, the lets blocks included) into one code array, each from
its entry.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dsl.env import Env
from dsl.errors import DslError
from dsl.forms import FORMS, HAND, Const, impure
from dsl.syntax import Node, to_text
from dsl.typecheck import analyse
from dsl.types import Type

# --- opcodes ----------------------------------------------------------------------------------
# (name, operand count); the number of an opcode is its index here.
_OPS: tuple[tuple[str, int], ...] = (
    ("HALT", 0),
    ("PUSH", 1),        # consts[k]
    ("SELF", 0),
    ("LOAD", 2),        # slot, width: me's storage
    ("BIND", 2),        # level, width
    ("POP", 1),         # n slots
    ("JMP", 1),
    ("JMPF", 1),        # pop a bool; jump when false
    ("PASS", 0),        # push the action (0, 0, 0, 0)
    # floats and bools
    ("MUL", 0), ("ADD", 0), ("SUB", 0), ("NEG", 0), ("SQUARE", 0), ("X2", 0),
    ("LESS", 0), ("EQ", 0), ("NOT", 0), ("AND", 0), ("OR", 0),
    ("DOT", 0), ("ALIGNMENT", 0), ("ALIGNED", 0),
    # vectors
    ("VADD", 0), ("VSUB", 0), ("MULFV", 0), ("X2V", 0), ("LEFT", 0), ("RIGHT", 0),
    ("DIR", 0), ("TO", 0), ("FROM", 0),
    # actions
    ("GO", 0), ("TURN", 0), ("GOTO", 0), ("USE", 0),
    # objects, templates and the world
    ("DISTANCE", 0), ("NEAR", 0), ("SEES", 0), ("EQUIPPED", 0), ("HOLDER", 0),
    ("GETTPL", 0), ("AMOUNT", 0), ("CLOSEST_T", 0), ("BEAMCAST", 0),
    ("RAYDIST", 0), ("GAP", 0), ("RUNDIST", 0), ("TILE", 0),
    # loops
    ("MD_INIT", 1), ("MD_NEXT", 2),
    ("CP_INIT", 3), ("CP_NEXT", 2),
    ("FOR_INIT", 1), ("FOR_NEXT", 1),      # end pc / body pc
    ("FE_INIT", 2), ("FE_NEXT", 2),        # level, end pc / level, body pc
    # effects and randomness
    ("STORE", 2),       # slot, width: pop the value into me's storage
    ("REWARD", 0), ("DESTROY", 0), ("DAMAGE", 0), ("THROW", 0), ("POSITION", 0), ("PUTON", 0),
    ("DROP", 0), ("CHANGE_TILE", 0), ("PAR", 0),
    ("COIN", 0), ("UNIFORM", 0), ("RANDDIR", 0),
    ("CREATE", 0),      # pop a template; push the new object, after its lets ran (a call)
    ("RET", 0),         # a lets block's end: back to its CREATE
)
OPCODES: dict[str, int] = {name: k for k, (name, _) in enumerate(_OPS)}
OPERANDS: tuple[int, ...] = tuple(n for _, n in _OPS)

WIDTH = {Type.VOID: 0, Type.BOOL: 1, Type.FLOAT: 1, Type.OBJECT: 1, Type.TEMPLATE: 1,
         Type.LIST: 1, Type.TILE: 1, Type.VECTOR: 2, Type.ACTION: 4}
MAX_LOOPS = 16          # nested maxDirection/closest loops the VM keeps state for
MAX_BINDERS = 32

# dsl.forms' bytecode column, by kind: rows that are plain postfix (arguments
# in order, then the opcode), rows that push a constant, rows compiled by
# hand below
_POSTFIX = {op: f.bytecode for op, f in FORMS.items()
            if isinstance(f.bytecode, str) and f.bytecode in OPCODES}
_CONSTS = {op: f.bytecode.value for op, f in FORMS.items() if isinstance(f.bytecode, Const)}
_SPECIAL = frozenset(op for op, f in FORMS.items() if f.bytecode == HAND)
SUPPORTED: frozenset[str] = frozenset(_POSTFIX) | frozenset(_CONSTS) | _SPECIAL


class Program(NamedTuple):
    code: np.ndarray        # int32: opcode, operands, opcode, ...
    consts: np.ndarray      # float64
    type: Type              # the program's type
    width: int              # how many stack slots its value takes
    stack: int              # the most stack slots it uses
    binders: int            # binder levels it needs (root binders included)
    text: str


def _pure(node: Node, res, bs: tuple) -> bool:
    return not impure(node, res, bs)


class _Emitter:
    def __init__(self, res, origin: str, into: _Emitter | None = None):
        """`into`: append to that emitter's code and constants (linking)."""
        self.res = res
        self.origin = origin
        self.code: list[int] = [] if into is None else into.code
        self.consts: list[float] = [] if into is None else into.consts
        self._const_at: dict[bytes, int] = {} if into is None else into._const_at
        self.depth = 0
        self.most = 0
        self.loops = 0
        self.most_loops = 0
        self.levels = 0

    # --- emission ------------------------------------------------------------------------
    def op(self, name: str, *operands: int, pops: int = 0, pushes: int = 0) -> int:
        at = len(self.code)
        assert len(operands) == OPERANDS[OPCODES[name]], name
        self.code.append(OPCODES[name])
        self.code.extend(int(x) for x in operands)
        self.depth -= pops
        assert self.depth >= 0, name
        self.depth += pushes
        self.most = max(self.most, self.depth)
        return at

    def const(self, value: float) -> int:
        key = np.float64(value).tobytes()       # by bits: -0.0 and NaN payloads kept apart
        k = self._const_at.get(key)
        if k is None:
            k = self._const_at[key] = len(self.consts)
            self.consts.append(float(value))
        return k

    def push(self, value: float) -> None:
        self.op("PUSH", self.const(value), pushes=1)

    def patch(self, at: int, index: int, value: int) -> None:
        self.code[at + 1 + index] = value

    def fail(self, node: Node, message: str):
        line, col = node.pos if node.pos else (None, None)
        raise DslError(message, line=line, col=col, origin=self.origin)

    # --- the walk ------------------------------------------------------------------------
    def expr(self, node: Node, bs: tuple) -> None:
        kind, data, t = self.res.get(node, bs)
        if kind == "var":
            self.levels = max(self.levels, data + 1)
            self.op("BIND", data, WIDTH[bs[data]], pushes=WIDTH[bs[data]])
        elif kind == "num":
            self.push(data)
        elif kind == "tile":
            self.push(float(ord(data)) if data else 0.0)
        elif kind == "template":
            self.push(float(data))
        elif kind == "load":
            if t not in WIDTH or t is Type.VOID:
                self.fail(node, f"a {t} sensor cannot be compiled to bytecode")
            self.op("LOAD", data, WIDTH[t], pushes=WIDTH[t])
        elif kind == "hole":
            self.fail(node, "a hole cannot be compiled; fill it first")
        else:
            self.rule(node, data, t, bs)

    def width(self, node: Node, bs: tuple) -> int:
        return WIDTH[self.res.get(node, bs)[2]]

    def rule(self, node: Node, r, t: Type, bs: tuple) -> None:
        op = r.op
        args = node.args
        if op in _CONSTS:
            self.push(_CONSTS[op])
            return
        name = _POSTFIX.get(op)
        if name is not None:
            for a in args:
                self.expr(a, bs)
            pops = sum(self.width(a, bs) for a in args)
            self.op(name, pops=pops, pushes=WIDTH[t])
            return
        if op == "SELF":
            self.op("SELF", pushes=1)
        elif op in ("IF_U", "IF"):
            self.if_(node, op == "IF_U", bs)
        elif op == "SEQ":
            for k, a in enumerate(args):
                self.expr(a, bs)
                w = self.width(a, bs)
                if k < len(args) - 1 and w:
                    self.op("POP", w, pops=w)
        elif op == "MAX_DIRECTION":
            self.maxdir(node, bs)
        elif op == "CLOSEST":
            self.closest(node, bs)
        elif op == "STORE":
            slot = self.res.get(args[0], bs)[1]
            self.expr(args[1], bs)
            w = self.width(args[1], bs)
            self.op("STORE", slot, w, pops=w)
        elif op == "FOR":
            self.expr(args[0], bs)
            self.enter_loop(node)
            init = self.op("FOR_INIT", 0, pops=1)
            body = len(self.code)
            self.statement(args[1], bs)
            self.op("FOR_NEXT", body)
            self.patch(init, 0, len(self.code))
            self.loops -= 1
        elif op == "FOREACH":
            level = len(bs)
            self.levels = max(self.levels, level + 1)
            self.expr(args[0], bs)
            self.enter_loop(node)
            init = self.op("FE_INIT", level, 0, pops=1)
            body = len(self.code)
            self.statement(args[1], bs + (Type.OBJECT,))
            self.op("FE_NEXT", level, body)
            self.patch(init, 1, len(self.code))
            self.loops -= 1
        else:       # pragma: no cover - every row is listed in dsl.forms
            self.fail(node, f"'{r.name}' ({op}) cannot be compiled to bytecode")

    def statement(self, node: Node, bs: tuple) -> None:
        """node for its effects: its value dropped."""
        self.expr(node, bs)
        w = self.width(node, bs)
        if w:
            self.op("POP", w, pops=w)

    def if_(self, node: Node, action: bool, bs: tuple) -> None:
        args = node.args
        self.expr(args[0], bs)
        jf = self.op("JMPF", 0, pops=1)
        base = self.depth
        self.branch(args[1], action, bs)
        jmp = self.op("JMP", 0)
        self.patch(jf, 0, len(self.code))
        self.depth = base
        if len(args) > 2:
            self.branch(args[2], action, bs)
        elif action:
            self.op("PASS", pushes=4)
        self.patch(jmp, 0, len(self.code))

    def branch(self, node: Node, action: bool, bs: tuple) -> None:
        """One branch of an if: an action if's statement branch yields PASS;
        a statement if drops its branches' values."""
        self.expr(node, bs)
        w = self.width(node, bs)
        is_action = self.res.get(node, bs)[2] is Type.ACTION
        if action and is_action:
            return
        if w:
            self.op("POP", w, pops=w)
        if action:
            self.op("PASS", pushes=4)

    def enter_loop(self, node: Node) -> None:
        self.loops += 1
        self.most_loops = max(self.most_loops, self.loops)
        if self.loops > MAX_LOOPS:
            self.fail(node, f"more than {MAX_LOOPS} nested loops (maxDirection, closest, for, foreach)")

    def maxdir(self, node: Node, bs: tuple) -> None:
        level = len(bs)
        self.levels = max(self.levels, level + 1)
        self.enter_loop(node)
        self.op("MD_INIT", level)
        body = len(self.code)
        self.expr(node.args[0], bs + (Type.VECTOR,))
        self.op("MD_NEXT", level, body, pops=1, pushes=2)
        self.loops -= 1

    def closest(self, node: Node, bs: tuple) -> None:
        level = len(bs)
        self.levels = max(self.levels, level + 1)
        inner = bs + (Type.OBJECT,)
        origin, pred, lst = node.args
        self.expr(origin, bs)
        self.expr(lst, bs)
        self.enter_loop(node)
        init = self.op("CP_INIT", level, int(_pure(pred, self.res, inner)), 0, pops=2)
        start = len(self.code)
        base = self.depth
        self.expr(pred, inner)
        self.op("CP_NEXT", level, start, pops=1)
        self.patch(init, 2, len(self.code))
        self.depth = base + 1           # both exits leave the best object
        self.most = max(self.most, self.depth)
        self.loops -= 1


def compile_bytecode(node: Node, env: Env, *, expected: Type | None = None,
                     origin: str = "program") -> Program:
    """Type-check `node` in `env` and compile it to a `Program` (DslError,
    one line, for an ill-typed program)."""
    root_type, res = analyse(node, env, expected, origin=origin)
    em = _Emitter(res, origin)
    _emit(em, node, env, origin)
    em.op("HALT")
    return Program(np.array(em.code, dtype=np.int32), np.array(em.consts, dtype=np.float64),
                   root_type, WIDTH[root_type], max(em.most, 1), em.levels, to_text(node))


def _emit(em: _Emitter, node: Node, env: Env, origin: str) -> None:
    em.levels = len(env.binders)
    try:
        em.expr(node, env.binders)
    except RecursionError:
        raise DslError("program too deep to compile to bytecode", origin=origin) from None
    if em.levels > MAX_BINDERS:
        raise DslError(f"more than {MAX_BINDERS} binder levels", origin=origin)


class ProgramSet:
    """Many programs linked into one code array (and one constant array),
    each run from its entry: a game's every program, with each template's
    lets block, which `create` calls (the native state's `lets` holds the
    blocks' entries).

        ps = ProgramSet()
        at = ps.add(node, env, expected=Type.ACTION)       # -> its entry pc
        sensors = ps.stores([(slot, node, type), ...], env)      # each value into its slot, then HALT
        turn = ps.stores(items, env, then=script)                # ... then the script's value
        lets = ps.stores(items, env, ret=True)                   # ... then RET (a lets block)
        code, consts = ps.code, ps.consts                  # after ps.finish()
    """

    def __init__(self):
        self._em = _Emitter(None, "")
        self.stack = 1              # the most stack slots one program uses
        self.binders = 0            # the most binder levels one program uses
        self.code = np.zeros(0, dtype=np.int32)
        self.consts = np.zeros(0)

    def _one(self, node: Node, env: Env, expected, origin: str) -> tuple[_Emitter, Type]:
        root_type, res = analyse(node, env, expected, origin=origin)
        em = _Emitter(res, origin, into=self._em)
        _emit(em, node, env, origin)
        self.stack = max(self.stack, em.most)
        self.binders = max(self.binders, em.levels)
        return em, root_type

    def add(self, node: Node, env: Env, *, expected: Type | None = None, origin: str = "program") -> int:
        """Link one program (its value left on the stack, then HALT); its entry."""
        at = len(self._em.code)
        em, _ = self._one(node, env, expected, origin)
        em.op("HALT")
        return at

    def stores(self, items, env: Env, *, ret: bool = False, then: Node | None = None,
               expected: Type | None = None, origin: str = "program") -> int:
        """Link a block evaluating each (slot, node, type) in turn and storing
        the value in me's storage slot (sensors; a template's lets with
        `ret`, the block `create` calls); `then`: a program run after them,
        its value left on the stack (an object's turn: its sensors, then its
        script, in one call); its entry."""
        at = len(self._em.code)
        for slot, node, typ in items:
            em, t = self._one(node, env, typ, origin)
            em.op("STORE", slot, WIDTH[t], pops=WIDTH[t])
        if then is not None:
            self._one(then, env, expected, origin)
        self._em.depth = 0
        self._em.op("RET" if ret else "HALT")
        return at

    def finish(self) -> ProgramSet:
        self.code = np.array(self._em.code, dtype=np.int32)
        self.consts = np.array(self._em.consts, dtype=np.float64)
        return self


def disassemble(prog: Program) -> list[str]:
    """The program's instructions, one a line (for debugging and tests)."""
    out = []
    code = prog.code
    pc = 0
    while pc < len(code):
        op = int(code[pc])
        name, n = _OPS[op]
        operands = [int(x) for x in code[pc + 1:pc + 1 + n]]
        text = f"{pc:4d} {name}" + "".join(f" {x}" for x in operands)
        if name == "PUSH":
            text += f"  ; {prog.consts[operands[0]]!r}"
        out.append(text)
        pc += 1 + n
    return out


__all__ = ["MAX_BINDERS", "MAX_LOOPS", "OPCODES", "OPERANDS", "Program", "ProgramSet", "SUPPORTED",
           "WIDTH", "compile_bytecode", "disassemble"]
