"""Compile a typed program to a fast Python function over a Perception.

The program is turned into Python source once and `exec`-ed. What makes it
fast:

* every distinct sub-expression is computed at most once per frame (the
  environment maps expression trees to local variables; an `if` branch sees
  what was computed before it, never what a sibling branch computed);
* `maxDirection` evaluates its body over all DIRECTIONS sampled directions at
  once with numpy: inside a lambda body a float is an array and a vector a pair
  of arrays; everything in the body that does not mention `#0` is computed
  once, as a scalar, outside it; vectors known to be unit length are never
  normalised again;
* rays are batched: the policy yields its ray requests instead of casting them
  one by one (see `_Codegen.action` for which rays go in which round).

Semantics of each construct: one emitter below per grammar row, documented in
docs/dsl.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from dsl.errors import DslError
from dsl.grammar import ALIGNED_COS, BY_NAME, DIRECTIONS, FAR, HOLE, LAMBDA_VAR, RAY_RULES
from dsl.perception import GAP, RAY, Action, Perception
from dsl.signature import Signature
from dsl.syntax import Node, parse, to_text
from dsl.typecheck import typecheck
from dsl.types import Type

EPS = 1e-9
TIE = 1e-9   # maxDirection values this close (relative) to the best count as tied
MAX_NESTING = 90  # Python refuses more than 100 levels of indentation


def direction_offsets(k: int = DIRECTIONS) -> np.ndarray:
    """Angles (radians, counter-clockwise from the facing) of the sampled
    directions, in tie-break order: 0, +1, -1, +2, -2, ... steps, so that among
    equal maxima the smallest turn wins, left before right."""
    steps = [0]
    for s in range(1, k // 2 + 1):
        steps.append(s)
        if len(steps) < k and s != k - s:
            steps.append(-s)
    return np.array(steps[:k], dtype=float) * (2 * math.pi / k)


_OFFSETS = direction_offsets()
_C = np.cos(_OFFSETS)
_S = np.sin(_OFFSETS)


# --- run-time helpers (semantics shared by many call sites) -----------------

def _unit(x, y, fx, fy):
    n = math.hypot(x, y)
    if n < EPS:
        return fx, fy
    return x / n, y / n


def _unit_v(x, y, fx, fy):
    n = np.hypot(x, y)
    ok = n >= EPS
    safe = np.where(ok, n, 1.0)
    return np.where(ok, x / safe, fx), np.where(ok, y / safe, fy)


_SWEEP = [None, None, None, None]


def _sweep(fx, fy):
    """The sampled directions for this facing (one-entry cache: a frame asks
    for them several times)."""
    c = _SWEEP
    if fx != c[0] or fy != c[1]:
        c[0], c[1], c[2], c[3] = fx, fy, _C * fx - _S * fy, _S * fx + _C * fy
    return c[2], c[3]


def _distance(P, a, b):
    if a is None or b is None:
        return FAR
    ax, ay = P.where(a)
    bx, by = P.where(b)
    return math.hypot(bx - ax, by - ay)


def _to(P, px, py, o):
    if o is None:
        return 0.0, 0.0
    ox, oy = P.where(o)
    return ox - px, oy - py


def _heading(P, o):
    if o is None:
        return 0.0, 0.0
    return P.heading(o)


def _goto(P, px, py, fx, fy, o):
    if o is None:
        return (fx, fy, False, False)
    ox, oy = P.where(o)
    dx, dy = ox - px, oy - py
    n = math.hypot(dx, dy)
    if n < EPS:
        return (fx, fy, True, False)
    ux, uy = dx / n, dy / n
    return (ux, uy, ux * fx + uy * fy >= ALIGNED_COS, False)


_GLOBALS = {
    "np": np, "math": math, "FAR": FAR, "ALIGNED_COS": ALIGNED_COS, "TIE": TIE,
    "_C": _C, "_S": _S, "_unit": _unit, "_unit_v": _unit_v, "_distance": _distance,
    "_sweep": _sweep, "_to": _to, "_heading": _heading, "_goto": _goto,
}


@dataclass(frozen=True)
class CompiledPolicy:
    """A program ready to run: `policy(P)` returns the frame's action."""

    node: Node
    fn: Callable        # fn(P) -> action, casting its rays with P.cast
    rounds: Callable    # the same as a generator yielding its ray requests, or
                        # None when the policy casts no rays (then call fn)
    source: str         # the generated Python, for reading and debugging

    @property
    def text(self) -> str:
        return to_text(self.node)

    @property
    def size(self) -> int:
        return self.node.size

    @property
    def staged(self) -> bool:
        return self.rounds is not None

    def __call__(self, P: Perception) -> Action:
        return self.fn(P)


class _Codegen:
    def __init__(self, sig: Signature):
        self.sig = sig
        self.lines: list[str] = []
        self.count = 0
        self.tindex = {name: i for i, name in enumerate(sig.templates)}
        self.ray_keys: dict[tuple[int, Node], int] = {}
        self._free0: dict[Node, bool] = {}
        self._depth: dict[Node, int] = {}
        self.leaves = 0
        self.emitters = {
            "2.5": self.e_const, "x2": self.e_x2, "*": self.e_mul,
            "distance": self.e_distance, "alignment": self.e_alignment,
            "aligned": self.e_aligned, "<": self.e_less, "==": self.e_eq,
            "not": self.e_not, "tile": self.e_tile,
            "raydist": self.e_ray, "rundist": self.e_ray, "gap": self.e_ray,
            "self": self.e_self, "none": self.e_none, "equipped": self.e_equipped,
            LAMBDA_VAR: self.e_lambda_var, "dir": self.e_dir, "to": self.e_to,
            "from": self.e_from, "left": self.e_left, "right": self.e_right,
            "-": self.e_sub, "maxDirection": self.e_maxdir,
        }

    # --- analysis ---------------------------------------------------------
    def free0(self, node: Node) -> bool:
        """Whether the value depends on the innermost lambda's #0 (so is an
        array over the sampled directions)."""
        got = self._free0.get(node)
        if got is None:
            if node.op == LAMBDA_VAR:
                got = True
            elif node.op == "maxDirection":
                got = False
            else:
                got = any(self.free0(a) for a in node.args)
            self._free0[node] = got
        return got

    def depth(self, node: Node) -> int:
        """How many rounds of rays it takes to know this value."""
        got = self._depth.get(node)
        if got is None:
            if node.op in RAY_RULES:
                got = 1 + self.depth(node.args[0])
            else:
                got = max((self.depth(a) for a in node.args), default=0)
            self._depth[node] = got
        return got

    @staticmethod
    def is_unit(node: Node) -> bool:
        """Statically a unit vector (never zero), so no need to normalise."""
        if node.op in (LAMBDA_VAR, "maxDirection"):
            return True
        if node.op in ("left", "right"):
            return _Codegen.is_unit(node.args[0])
        return node.op == "dir" and node.args[0].op == "self"

    def ray_key(self, node: Node) -> tuple[int, int]:
        kind = GAP if node.op == "gap" else RAY
        key = self.ray_keys.setdefault((kind, node.args[0]), len(self.ray_keys))
        return key, kind

    def first_round_rays(self, node: Node) -> list[Node]:
        """Rays under `node` whose directions need no other ray, once per key."""
        seen, out = set(), []
        for n in node.walk():
            if n.op in RAY_RULES and self.depth(n.args[0]) == 0:
                key = self.ray_key(n)
                if key not in seen:
                    seen.add(key)
                    out.append(n)
        return out

    # --- emission ---------------------------------------------------------
    def fresh(self, prefix: str = "v") -> str:
        self.count += 1
        return f"{prefix}{self.count}"

    def emit(self, ind: int, text: str):
        self.lines.append("    " * ind + text)

    def value(self, node: Node, env: dict, ind: int):
        """Emit code computing `node` (unless already in `env`); return the
        expression(s) holding it: a string, or an (x, y) pair for vectors."""
        got = env.get(node)
        if got is not None:
            return got
        if node.op in self.sig.sensors:
            got = self.e_sensor(node, env, ind)
        else:
            got = self.emitters[node.op](node, env, ind)
        env[node] = got
        return got

    def assign(self, ind: int, expr: str, prefix: str = "v") -> str:
        name = self.fresh(prefix)
        self.emit(ind, f"{name} = {expr}")
        return name

    def assign2(self, ind: int, expr: str) -> tuple[str, str]:
        x, y = self.fresh("x"), self.fresh("y")
        self.emit(ind, f"{x}, {y} = {expr}")
        return x, y

    def unit(self, node: Node, env: dict, ind: int) -> tuple[str, str]:
        """The unit direction of a vector expression (zero -> facing)."""
        key = ("unit", node)
        got = env.get(key)
        if got is None:
            x, y = self.value(node, env, ind)
            if self.is_unit(node):
                got = (x, y)
            else:
                fn = "_unit_v" if self.free0(node) else "_unit"
                got = self.assign2(ind, f"{fn}({x}, {y}, fx, fy)")
            env[key] = got
        return got

    def ray_range(self, env: dict, ind: int) -> str:
        got = env.get("RR")
        if got is None:
            got = env["RR"] = self.assign(ind, "P.ray_range", "RR")
        return got

    # --- constructs: floats -------------------------------------------------
    def e_const(self, node, env, ind):
        return "2.5"

    @staticmethod
    def literal(text: str) -> float | None:
        try:
            return float(text)
        except ValueError:
            return None

    def e_x2(self, node, env, ind):
        a = self.value(node.args[0], env, ind)
        if self.literal(a) is not None:
            return repr(2.0 * self.literal(a))
        return self.assign(ind, f"2.0 * {a}")

    def e_mul(self, node, env, ind):
        a = self.value(node.args[0], env, ind)
        b = self.value(node.args[1], env, ind)
        if self.literal(a) is not None and self.literal(b) is not None:
            return repr(self.literal(a) * self.literal(b))
        return self.assign(ind, f"{a} * {b}")

    def e_distance(self, node, env, ind):
        a, b = node.args
        if b.op == "self":
            a, b = b, a
        if a.op == "self" and b.op != "self":  # shares (to b) with the rest of the program
            o = self.value(b, env, ind)
            x, y = self.value(Node("to", (b,)), env, ind)
            return self.assign(ind, f"(FAR if {o} is None else math.hypot({x}, {y}))")
        return self.assign(ind, f"_distance(P, {self.value(a, env, ind)}, {self.value(b, env, ind)})")

    def cosine(self, node, env, ind) -> str:
        ux, uy = self.unit(node.args[0], env, ind)
        vx, vy = self.unit(node.args[1], env, ind)
        return f"{ux} * {vx} + {uy} * {vy}"

    def e_alignment(self, node, env, ind):
        return self.assign(ind, self.cosine(node, env, ind))

    def e_ray(self, node, env, ind):
        key, _kind = self.ray_key(node)
        slot = ("ray", key)
        got = env.get(slot)
        if got is None:
            self.need(ind, [node], env)
            d, t = self.fresh("d"), self.fresh("t")
            self.emit(ind, f"{d}, {t} = R[{key}]")
            got = env[slot] = (d, t)
        d, t = got
        if node.op != "rundist":
            return d
        idx = self.tindex[node.args[1].op]
        rr = self.ray_range(env, ind)
        if self.free0(node):
            return self.assign(ind, f"np.where({t} == {idx}, {d}, {rr})")
        return self.assign(ind, f"({d} if {t} == {idx} else {rr})")

    # --- booleans -----------------------------------------------------------
    def e_less(self, node, env, ind):
        a = self.value(node.args[0], env, ind)
        b = self.value(node.args[1], env, ind)
        return self.assign(ind, f"{a} < {b}", "b")

    def e_eq(self, node, env, ind):
        a = self.value(node.args[0], env, ind)
        b = self.value(node.args[1], env, ind)
        return self.assign(ind, f"{a} == {b}", "b")

    def e_not(self, node, env, ind):
        return self.assign(ind, f"not {self.value(node.args[0], env, ind)}", "b")

    def e_aligned(self, node, env, ind):
        return self.assign(ind, f"{self.cosine(node, env, ind)} >= ALIGNED_COS", "b")

    def e_tile(self, node, env, ind):
        x, y = self.value(node.args[0], env, ind)
        return self.assign(ind, f"P.tile(px + {x}, py + {y})", "b")

    # --- objects ------------------------------------------------------------
    def e_self(self, node, env, ind):
        return self.assign(ind, "P.me", "o")

    def e_none(self, node, env, ind):
        return "None"

    def e_equipped(self, node, env, ind):
        o = self.value(node.args[0], env, ind)
        return self.assign(ind, f"(None if {o} is None else P.equipped({o}))", "o")

    def e_sensor(self, node, env, ind):
        t = self.sig.sensors[node.op]
        if t is Type.OBJECT:
            return self.assign(ind, f"P.obj({node.op!r})", "o")
        if t is Type.VECTOR:
            return self.assign2(ind, f"P.vec({node.op!r})")
        return self.assign(ind, f"P.val({node.op!r})", "s")

    # --- vectors ------------------------------------------------------------
    def e_lambda_var(self, node, env, ind):
        self.emit(ind, "DX, DY = _sweep(fx, fy)")
        return ("DX", "DY")

    def e_dir(self, node, env, ind):
        if node.args[0].op == "self":
            return ("fx", "fy")
        return self.assign2(ind, f"_heading(P, {self.value(node.args[0], env, ind)})")

    def e_to(self, node, env, ind):
        if node.args[0].op == "self":
            return ("0.0", "0.0")
        return self.assign2(ind, f"_to(P, px, py, {self.value(node.args[0], env, ind)})")

    def e_from(self, node, env, ind):
        x, y = self.value(Node("to", node.args), env, ind)
        return self.assign(ind, f"-{x}", "x"), self.assign(ind, f"-{y}", "y")

    def e_left(self, node, env, ind):
        x, y = self.value(node.args[0], env, ind)
        return self.assign(ind, f"-{y}", "x"), x

    def e_right(self, node, env, ind):
        x, y = self.value(node.args[0], env, ind)
        return y, self.assign(ind, f"-{x}", "y")

    def e_sub(self, node, env, ind):
        ax, ay = self.value(node.args[0], env, ind)
        bx, by = self.value(node.args[1], env, ind)
        return self.assign(ind, f"{ax} - {bx}", "x"), self.assign(ind, f"{ay} - {by}", "y")

    def e_maxdir(self, node, env, ind):
        body = node.args[0]
        if not self.free0(body):  # constant over directions: the first, the facing
            return ("fx", "fy")
        b = self.value(body, env, ind)
        m = self.assign(ind, f"{b}.max()", "m")
        i = self.assign(ind, f"int(({b} >= {m} - TIE * (1.0 + abs({m}))).argmax())", "i")
        dx, dy = self.value(Node(LAMBDA_VAR), env, ind)
        return self.assign(ind, f"float({dx}[{i}])", "x"), self.assign(ind, f"float({dy}[{i}])", "y")

    # --- rays ---------------------------------------------------------------
    def request(self, ind: int, ray_nodes: list[Node], env: dict, predicted: dict | None = None):
        """Emit one round of rays: `ray_nodes` for sure (directions computable
        now), plus, when `predicted` maps leaf ids to ray lists, the rays of
        the leaf this policy reached last frame. Marks the sure ones available."""
        parts = []
        for rn in ray_nodes:
            key, kind = self.ray_key(rn)
            if ("req", key) in env:
                continue
            ux, uy = self.unit(rn.args[0], env, ind)
            parts.append(f"({key}, {kind}, {ux}, {uy})")
            env[("req", key)] = True
        guesses = {leaf: [r for r in rays if ("req", self.ray_key(r)[0]) not in env]
                   for leaf, rays in (predicted or {}).items()}
        guesses = {leaf: rays for leaf, rays in guesses.items() if rays}
        if not guesses:
            if parts:
                self.emit(ind, f"R.update(ROUND([{', '.join(parts)}]))")
            return
        self.emit(ind, f"Q = [{', '.join(parts)}]")
        word = "if"
        for leaf, rays in guesses.items():
            self.emit(ind, f"{word} LAST[0] == {leaf}:")
            scratch = dict(env)  # values computed here are not known outside
            for rn in rays:
                key, kind = self.ray_key(rn)
                ux, uy = self.unit(rn.args[0], scratch, ind + 1)
                self.emit(ind + 1, f"Q.append(({key}, {kind}, {ux}, {uy}))")
            word = "elif"
        self.emit(ind, "if Q:")
        self.emit(ind + 1, "R.update(ROUND(Q))")

    def need(self, ind: int, ray_nodes: list[Node], env: dict):
        """Emit one round for those of `ray_nodes` not already answered: rays
        that were only guessed are checked at run time."""
        todo = [rn for rn in ray_nodes if ("req", self.ray_key(rn)[0]) not in env]
        if not todo:
            return
        self.emit(ind, "M = []")
        for rn in todo:
            key, kind = self.ray_key(rn)
            self.emit(ind, f"if {key} not in R:")
            scratch = dict(env)
            ux, uy = self.unit(rn.args[0], scratch, ind + 1)
            self.emit(ind + 1, f"M.append(({key}, {kind}, {ux}, {uy}))")
            env[("req", key)] = True
        self.emit(ind, "if M:")
        self.emit(ind + 1, "R.update(ROUND(M))")

    def leaf_paths(self, node: Node, path: list[Node], out: dict):
        """Leaf id -> the sweeps (rays over all directions, needing no other
        ray) that reaching that leaf evaluates: its guards' and its own."""
        if node.op == "if":
            here = path + [node.args[0]]
            self.leaf_paths(node.args[1], here, out)
            self.leaf_paths(node.args[2], here, out)
            return
        self.leaves += 1
        node_id = self.leaves
        sweeps = []
        for part in path + [node]:
            sweeps += [r for r in self.first_round_rays(part) if self.free0(r)]
        out[id(node), node_id] = sweeps

    # --- actions ------------------------------------------------------------
    def action(self, node: Node, env: dict, ind: int, first: bool = True):
        """Emit the decision tree and decide which rays go in which round.

        Guards that need no rays are decided first. At the first guard that
        needs rays, one round asks for that guard's rays, for every
        single-direction ray anywhere below it (a few extra rays cost less than
        another round) and for the sweeps over all directions along the path
        this policy took last frame (choices repeat from frame to frame); a
        sweep on another path waits until it is reached. So most frames cast
        one batch, and no sweep is cast that is not used."""
        if ind > MAX_NESTING:
            raise DslError(f"the program nests 'if' more than {MAX_NESTING} levels deep")
        if node.op == "if":
            guard = node.args[0]
            if self.depth(guard) > 0:
                if first:
                    scalars = [r for r in self.first_round_rays(node) if not self.free0(r)]
                    self.request(ind, self.first_round_rays(guard) + scalars, env,
                                 self.predictions.get(id(node)))
                    first = False
                else:
                    self.need(ind, self.first_round_rays(guard), env)
            g = self.value(guard, env, ind)
            self.emit(ind, f"if {g}:")
            self.action(node.args[1], dict(env), ind + 1, first)
            self.emit(ind, "else:")
            self.action(node.args[2], dict(env), ind + 1, first)
            return
        rays = self.first_round_rays(node)
        if first:
            self.request(ind, rays, env)
        else:
            self.need(ind, rays, env)
        if id(node) in self.leaf_ids:
            self.emit(ind, f"LAST[0] = {self.leaf_ids[id(node)]}")
        if node.op == "go":
            ux, uy = self.unit(node.args[0], env, ind)
            self.emit(ind, f"return ({ux}, {uy}, True, False)")
        elif node.op == "goto":
            o = self.value(node.args[0], env, ind)
            self.emit(ind, f"return _goto(P, px, py, fx, fy, {o})")
        elif node.op == "use":
            self.emit(ind, "return (fx, fy, True, True)")
        else:
            raise DslError(f"cannot compile '{to_text(node)}' as an action")

    def program(self, node: Node):
        """Plan the leaf predictions, then emit the body."""
        self.predictions: dict[int, dict[int, list[Node]]] = {}
        self.leaf_ids: dict[int, int] = {}

        def plan(n: Node, first: bool):
            if n.op != "if":
                return
            if first and self.depth(n.args[0]) > 0:
                paths: dict = {}
                self.leaf_paths(n, [], paths)
                pred = {}
                for (nid, leaf), sweeps in paths.items():
                    self.leaf_ids[nid] = leaf
                    pred[leaf] = sweeps
                if any(pred.values()):
                    self.predictions[id(n)] = pred
                else:
                    for nid, _leaf in paths:
                        del self.leaf_ids[nid]
                return
            plan(n.args[1], first)
            plan(n.args[2], first)

        plan(node, True)
        self.action(node, {}, 1)


def compile_node(node: Node, sig: Signature, *, checked: bool = False) -> CompiledPolicy:
    """Compile a program tree (type-checked here unless `checked`)."""
    ops = {n.op for n in node.walk()}
    if not checked:
        typecheck(node, sig)     # rejects holes too
    elif HOLE in ops:
        raise DslError("a sketch with a HOLE cannot run; fill the hole first")
    gen = _Codegen(sig)
    staged = not ops.isdisjoint(RAY_RULES)
    gen.program(node)
    head = ["def _policy(P):", "    px, py = P.pos", "    fx, fy = P.facing"]
    if staged:
        head.append("    R = {}")
    source = "\n".join(head + gen.lines) + "\n"
    scope = dict(_GLOBALS)
    scope["LAST"] = [0]  # the leaf reached last frame, a hint for ray batching
    name = f"<policy {to_text(node)[:60]}>"
    exec(compile(source.replace("ROUND(", "P.cast("), name, "exec"), scope)
    direct = scope["_policy"]
    rounds = None
    if staged:
        exec(compile(source.replace("ROUND(", "(yield "), name, "exec"), scope)
        rounds = scope["_policy"]
    return CompiledPolicy(node, direct, rounds, source)


def compile_program(program: str | Node, sig: Signature, origin: str = "program") -> CompiledPolicy:
    """Parse (if text), type-check and compile a program."""
    if isinstance(program, str):
        node = parse(program, origin=origin)
        typecheck(node, sig, source=program, origin=origin)
    else:
        node = program
        typecheck(node, sig, origin=origin)
    return compile_node(node, sig, checked=True)


assert set(BY_NAME) - {"go", "goto", "use", "if"} <= set(_Codegen(Signature()).emitters), \
    "every grammar row needs an emitter"
