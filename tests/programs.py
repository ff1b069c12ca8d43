"""Random well-typed programs read off the grammar table (dsl.grammar.RULES),
for the tests that compare the compiler with tests/oracle.py."""
from __future__ import annotations

import random

from dsl.env import Env
from dsl.grammar import RULES
from dsl.syntax import Node, number, tile_code
from dsl.types import Type

A, B, F, V, O, T, L, TL, VOID = (Type.ACTION, Type.BOOL, Type.FLOAT, Type.VECTOR, Type.OBJECT,
                                 Type.TEMPLATE, Type.LIST, Type.TILE, Type.VOID)

TEMPLATES = ("Mouse", "Cat", "Cheese", "Rock")
NAMES = {"cat": (0, O), "cheese": (1, O), "n": (2, B), "d": (3, F), "v": (4, V),
         "a": (5, L), "score": (6, F)}
LITERALS = (0.0, 0.5, 1.0, 2.0, -1.0, 3.7, 1e-4, 100.0)

# rows the generator never picks: pseudo rows (handled as leaves), statements
# that loop or change the set of objects (tested by hand)
_SKIP = {"FLOAT", "TILE_VALUE", "TEMPLATE", "LOAD", "FOR", "FOREACH", "CREATE", "DESTROY",
         "DAMAGE", "PUTON", "DROP", "THROW", "POSITION_FF", "POSITION_V", "PAR", "DBVAR"}
_EFFECT_OK = {"REWARD", "CHANGE_TILE_TO", "STORE", "SEQ", "IF"}


def program_env(effects: bool = False, tiles: bool = True, binders=()) -> Env:
    return Env(names=NAMES, templates=TEMPLATES, binders=binders, effects=effects, tiles=tiles)


class ProgramGen:
    def __init__(self, seed: int, env: Env, max_depth: int = 4):
        self.rng = random.Random(seed)
        self.env = env
        self.max_depth = max_depth
        self.rows = [r for r in RULES if r.op not in _SKIP
                     and (not r.effect or (env.effects and r.op in _EFFECT_OK))
                     and (r.requires != "tiles" or env.tiles)
                     and (env.effects or r.op not in ("SEQ", "IF", "STORE"))]

    def leaves(self, t: Type, bs: tuple) -> list[Node]:
        out = [Node(r.name) for r in self.rows if r.ret is t and not r.args]
        out += [Node(f"#{k}") for k, bt in enumerate(bs) if bt is t] * 4
        out += [Node(n) for n, (_s, nt) in self.env.names.items() if nt is t]
        if t is T:
            out += [Node(n) for n in self.env.templates]
        if t is F:
            out += [number(x) for x in LITERALS]
        if t is TL:
            out += [tile_code(c) for c in "EG"]
        return out

    def gen(self, t: Type, depth: int = 0, bs: tuple = ()) -> Node:
        rng = self.rng
        leaves = self.leaves(t, bs)
        compound = [r for r in self.rows if r.ret is t and r.args]
        if t is VOID:
            compound = [r for r in self.rows if r.op in ("REWARD", "STORE", "SEQ", "IF")]
        if leaves and (depth >= self.max_depth or not compound
                       or (depth >= 2 and rng.random() < 0.35)):
            return rng.choice(leaves)
        if depth >= self.max_depth + 2 and not leaves:
            compound = [r for r in compound if r.op not in ("SEQ", "IF", "IF_U", "MAX_DIRECTION")] or compound
        weights = [3 if r.group != "script" else 1 for r in compound]
        r = rng.choices(compound, weights)[0]
        return self.build(r, depth, bs)

    def build(self, r, depth: int, bs: tuple) -> Node:
        g, d = self.gen, depth + 1
        op = r.op
        if op == "MAX_DIRECTION":
            level = len(bs)
            body = g(F, d, bs + (V,))
            if not any(n.op == f"#{level}" for n in body.walk()):
                body = Node("*", (body, Node("raydist", (Node(f"#{level}"),))))
            return Node("maxDirection", (body,))
        if op == "CLOSEST":
            level = len(bs)
            pred = g(B, d, bs + (O,))
            if not any(n.op.startswith("#") for n in pred.walk()):
                pred = Node("and", (pred, Node("not", (Node("==", (Node(f"#{level}"), Node("none"))),))))
            return Node("closest", (g(O, d, bs), pred, g(L, d, bs)))
        if op == "CLOSEST_T":
            name = Node(self.rng.choice(self.env.templates))
            return Node("closest", (g(O, d, bs), name, g(L, d, bs)))
        if op in ("IF_U", "IF"):
            branch = A if op == "IF_U" else VOID
            args = [g(B, d, bs), g(branch, d, bs)]
            if self.rng.random() < 0.7:
                args.append(g(branch, d, bs))
            return Node("if", tuple(args))
        if op == "SEQ":
            return Node("seq", tuple(g(VOID, d, bs) for _ in range(self.rng.randint(2, 3))))
        if op == "STORE":
            name = self.rng.choice(["score", "d"])
            return Node("=", (Node(name), g(F, d, bs)))
        return Node(r.name, tuple(g(a, d, bs) for a in r.args))


def random_program(seed: int, t: Type = A, env: Env | None = None, max_depth: int = 4) -> Node:
    env = env or program_env()
    return ProgramGen(seed, env, max_depth).gen(t, 0, env.binders)
