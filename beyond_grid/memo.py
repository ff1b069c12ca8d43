"""The behavioural memo: a tree of recorded trajectories per seed.

Same effects in the same states give the same trajectory (the engine is
deterministic, and its generator is part of the state: the same
trajectory draws the same numbers), so a candidate policy
that, at every recorded policy call, has the same *effect* as the recorded
one (the heading after the turn, forward/back/stand, `use` where the
template has an onUse) gets the recorded score without a frame simulated.

A tree per seed. A node holds a run of policy calls (global call indices
`start ..`) with, per call: a compact snapshot of what a policy may read
(positions, headings, templates, holders, the caller's sensors, the tiles),
the raw action and its effect; every `CHECKPOINT` frames a full `State`
copy; the episode's end (score, frames); its children by the call index
where they branch off. Checking a candidate: its `dsl.frames` plan over a
node's calls, chunk by chunk (leaf values computed on the snapshots once
per chunk and kept), gives the first call whose effect differs; a child
branching there with the candidate's effect is followed; else the candidate
is simulated from the last checkpoint before that call (frames it repeats
exactly, as it acts like the recording there) and the new branch recorded.

Exactness: a candidate's score is, bit for bit, its plain rollout's:
actions are compared by their bits first, and where they differ the effect
(heading after `movement.turn_toward`) is computed with the same operations
(numpy's elementwise float64 arithmetic rounds as Python's). Programs that draw
random numbers or have effects, and any candidate whose check raises, are
simulated plainly. tests/test_memo.py holds it to that on every game.

Memory: `max_bytes` per memo (one per worker); beyond it the leaf values and
then the least recently used childless nodes are dropped (they are rebuilt
when needed: eviction costs time, never exactness).
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any

import numpy as np

from beyond_grid import movement as mv
from beyond_grid.engine import NONE, Sim
from dsl.errors import DslError
from dsl.frames import NotPlannable, frame_plan, nbytes, pack
from dsl.types import Type

FIRST_CHUNK = 8         # calls in a node's first block of leaf values; each next block doubles,
MAX_CHUNK = 1024        # up to this (most candidates differ early: their leaves stay cheap)
CHECKPOINT = 64         # frames between full state copies
_I64 = np.int64


@dataclass
class MemoResult:
    score: float
    frames: int         # the episode's length (as a plain rollout's)
    simulated: int      # frames simulated for it
    checked: int        # recorded policy calls it was checked against
    hit: bool           # no frame simulated


class _Node:
    __slots__ = ("start", "parent", "frame", "obj", "bnf", "use", "ax", "ay", "hx", "hy", "ex", "ey",
                 "flat", "off", "meta", "ckpts", "children", "score", "end_frame", "cache", "nbytes", "used", "alive")
    # per call, set by _Recorder.finish: frame, acting object, raw action (bnf, use, ax, ay),
    # heading before (hx, hy) and after the turn (ex, ey), the snapshot (flat, off, meta)
    frame: np.ndarray
    obj: np.ndarray
    bnf: np.ndarray
    use: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    flat: np.ndarray        # the snapshots' floats (X, Y, HX, HY per call, from off[call])
    off: np.ndarray
    meta: list              # per call: (TPL, ALIVE, EQ, HOLD lists; derived tuples; storage; surface)
    score: float
    end_frame: int
    nbytes: int

    def __init__(self, start: int, parent: _Node | None):
        self.start = start
        self.parent = parent
        self.children: dict[int, list[_Node]] = {}
        self.cache: dict = {}
        self.ckpts: list = []       # (frame, calls before it, State)
        self.used = 0
        self.alive = True

    @property
    def n(self) -> int:
        return len(self.frame)


class _Recorder(Sim):
    """A Sim that records the policy's calls from global call `record_from` on."""

    def __init__(self, game, state, policy, calls: int, record_from: int, node: _Node, ckpt_from: int):
        super().__init__(game, state, None)
        self.calls = calls
        self.record_from = record_from
        self.node = node
        self.ckpt_from = ckpt_from      # frames at or past this are the new branch's
        self.calls_rec: list = []      # per call: (frame, object, bnf, use, ax, ay, hx, hy)
        self.flat: list = []           # per call: X, Y, HX, HY of every slot, one after the other
        self.offs: list = []           # per call: where its floats start in `flat`
        self.meta: list = []           # per call: (ints, derived tuples, the caller's storage, surface)
        self._ints: Any = None
        self.extra_bytes = 0           # what the per-call metadata holds beyond its references
        self._surface = state.surface.copy()
        self._dirty = False
        self.T_player = game.T[game.player_index]
        self.policy = self._wrap(policy, self.T_player)

    # tiles change: the next snapshot takes a fresh copy of the surface
    def change_tile(self, o, code):
        got = super().change_tile(o, code)
        if got:
            self._dirty = True
        return got

    def rewrite_tiles(self, old, new):
        super().rewrite_tiles(old, new)
        self._dirty = True

    def step(self):
        s = self.state
        if s.frame % CHECKPOINT == 0 and s.frame >= self.ckpt_from:
            self.node.ckpts.append((s.frame, self.calls, s.copy()))
        return super().step()

    def _wrap(self, policy, T):
        """The policy, recording each call from `record_from` on (Sim._act
        then applies the action as usual; the other objects' programs run
        untouched)."""
        calls, flat, offs, meta = self.calls_rec, self.flat, self.offs, self.meta
        has_use = T.on_use is not None

        def recorded(rt, o, binders=()):
            k = self.calls
            self.calls = k + 1
            if k < self.record_from:
                return policy(rt, o, binders)
            # what the policy may read, before it runs
            if self._dirty:
                self._surface = self.state.surface.copy()
                self._dirty = False
                self.extra_bytes += self._surface.nbytes + 112
            key = (self.TPL, self.ALIVE, self.EQ, self.HOLD)
            if self._ints is None or self._ints != key:
                self._ints = tuple(list(x) for x in key)
                self.extra_bytes += 4 * (56 + 8 * len(self.TPL)) + 64
                self._derived = (self._objs, self._of, self._blockers, self._colliders)
            elif self._derived[0] is not self._objs:
                self._derived = (self._objs, self._of, self._blockers, self._colliders)
            st = self.storage[o]
            if st is not None:
                self.extra_bytes += 40 + 8 * len(st)
            offs.append(len(flat))
            flat.extend(self.X)
            flat.extend(self.Y)
            flat.extend(self.HX)
            flat.extend(self.HY)
            meta.append((self._ints, self._derived, None if st is None else tuple(st), self._surface))
            act = policy(rt, o, binders)
            if act is None:
                act = (0, False, 0.0, 0.0)
            bnf, use, ax, ay = act
            # use without an onUse does nothing
            calls.append((self.state.frame, o, bnf, use and has_use, float(ax), float(ay),
                          self.HX[o], self.HY[o]))
            return act
        recorded.frame_blind = hasattr(policy, "source")     # type: ignore[attr-defined]
        return recorded

    def finish(self) -> None:
        node = self.node
        n = len(self.calls_rec)
        cols = list(zip(*self.calls_rec)) if n else [()] * 8
        node.frame = np.array(cols[0], dtype=_I64)
        node.obj = np.array(cols[1], dtype=_I64)
        node.bnf = np.array(cols[2], dtype=_I64)
        node.use = np.array(cols[3], dtype=bool)
        for k, c in zip(("ax", "ay", "hx", "hy"), cols[4:]):
            setattr(node, k, np.array(c, dtype=float))
        # the headings after the turns, all at once (the same bits as Sim._act's)
        node.ex, node.ey = _effects(node.hx, node.hy, node.ax, node.ay, self.T_player)
        node.flat = np.array(self.flat, dtype=float)
        node.off = np.array(self.offs, dtype=_I64)
        node.meta = self.meta
        node.score = self.state.score
        node.end_frame = self.state.frame
        node.nbytes = _node_bytes(node) + self.extra_bytes


def _node_bytes(node: _Node) -> int:
    # per call: 10 numbers, its floats, a row of `meta` (a tuple and its list slot)
    b = 10 * 8 * node.n + node.flat.nbytes + 80 * node.n + 400
    for _f, _c, st in node.ckpts:
        b += (st._f.nbytes + st._i.nbytes + st.contact.nbytes + st.surface.nbytes + 1200
              + sum(0 if v is None else 64 + 8 * len(v) for v in st.storage))
    return b


class _Replay(Sim):
    """The recorded world at one call, as a Runtime for a leaf's compiled code."""

    def __init__(self, game, state):
        super().__init__(game, state)       # a Sim over the seed's initial state; show() replaces its view
        self.storage = [None] * len(state.storage)
        self._me = -1

    def show(self, node: _Node, j: int, me: int) -> None:
        """The world as the policy saw it at node's call j."""
        ints, derived, store, surface = node.meta[j]
        n = len(ints[0])
        a = int(node.off[j])
        f = node.flat
        self.X = f[a:a + n].tolist()
        self.Y = f[a + n:a + 2 * n].tolist()
        self.HX = f[a + 2 * n:a + 3 * n].tolist()
        self.HY = f[a + 3 * n:a + 4 * n].tolist()
        self.TPL, self.ALIVE, self.EQ, self.HOLD = ints
        self._objs, self._of, self._blockers, self._colliders = derived
        if self._me >= 0:
            self.storage[self._me] = None
        self.storage[me] = store
        self._me = me
        self.state.surface = surface
        self._cache.clear()


class _Frames:
    """dsl.frames.Frames over one chunk of a node's calls."""

    def __init__(self, memo: _SeedMemo, node: _Node, c: int):
        a, b = _chunk(c)
        b = min(node.n, b)
        self.memo = memo
        self.node = node
        self.c = c
        self.a = a
        self.n = b - a
        self.me = node.obj[a:b]
        self.hx = node.hx[a:b]
        self.hy = node.hy[a:b]

    def leaf(self, n, fn, t):
        key = (n, self.c)
        cache = self.node.cache
        got = cache.get(key)
        if got is None:
            got = self.memo.leaf_values(self.node, self.a, self.n, fn, t)
            cache[key] = got
            self.memo.owner.account(nbytes(got))
        return got


class _SeedMemo:
    def __init__(self, owner: TrajectoryMemo, seed: int):
        self.owner = owner
        self.seed = seed
        self.game = owner.game
        self.root: _Node | None = None
        self.replay: _Replay | None = None

    def leaf_values(self, node: _Node, a: int, n: int, fn, t):
        rp = self.replay
        if rp is None:
            rp = self.replay = _Replay(self.game, self.game.initial_state(self.seed))
        objs = node.obj
        vals = []
        for j in range(a, a + n):
            me = int(objs[j])
            rp.show(node, j, me)
            vals.append(fn(rp, me, ()))
        return pack(vals, t)

    # --- simulating ------------------------------------------------------------------
    def simulate(self, parent: _Node | None, at: int, policy, frames_limit: int):
        """A new node branching off `parent` at call `at` (the root if parent is
        None), simulated with `policy`; (node, frames simulated)."""
        game = self.game
        node = _Node(at, parent)
        if parent is None:
            state = game.initial_state(self.seed)
            calls = 0
            ckpt_from = 0
        else:
            holder = _node_at(parent, at)
            f_at = int(holder.frame[at - holder.start])
            _frame, calls, st = _checkpoint(parent, at)
            state = st.copy()
            ckpt_from = f_at
        f0 = state.frame
        sim = _Recorder(game, state, policy, calls, at, node, ckpt_from)
        skipped = 0
        if sim.player_count() > 0:
            _done, skipped = sim.play(frames_limit)      # as Episode.run plays it
        sim.finish()
        if parent is not None:
            parent.children.setdefault(at, []).append(node)
        self.owner.account(node.nbytes)
        self.owner.nodes.append(node)
        return node, sim.state.frame - f0 - skipped

    # --- checking --------------------------------------------------------------------------
    def run(self, plan, policy, T, frames_limit: int) -> MemoResult:
        owner = self.owner
        owner.clock += 1
        if self.root is None:
            node, sim = self.simulate(None, 0, policy, frames_limit)
            self.root = node
            node.used = owner.clock
            return MemoResult(node.score, node.end_frame, sim, 0, False)
        node = self.root
        i = 0
        checked = 0
        while True:
            node.used = owner.clock
            d, eff, seen = self.diverge(node, i, plan, T)
            checked += seen
            if d is None:
                return MemoResult(node.score, node.end_frame, 0, checked, True)
            at = node.start + d
            nxt = None
            for ch in node.children.get(at, ()):
                if ch.alive and ch.bnf[0] == eff[0] and ch.use[0] == eff[1] and \
                        _same(ch.ex[0], eff[2]) and _same(ch.ey[0], eff[3]):
                    nxt = ch
                    break
            if nxt is None:
                new, sim = self.simulate(node, at, policy, frames_limit)
                new.used = owner.clock
                return MemoResult(new.score, new.end_frame, sim, checked, False)
            node = nxt
            i = 1

    def diverge(self, node: _Node, i: int, plan, T):
        """The first local call index >= i at which the plan's effect differs
        from the node's, its effect (bnf, use, hx, hy), and how many calls were
        compared; (None, None, compared) if none does."""
        n = node.n
        seen = 0
        has_use = T.on_use is not None
        c = _chunk_of(i)
        while _chunk(c)[0] < n:
            fr = _Frames(self, node, c)
            bnf, use, ax, ay = plan(fr)
            a = fr.a
            lo = max(i - a, 0)
            sl = slice(a + lo, a + fr.n)
            bnf, use, ax, ay = bnf[lo:], use[lo:], ax[lo:], ay[lo:]
            if not has_use:
                use = np.zeros(len(use), dtype=bool)
            ruse = node.use[sl]
            raw = (bnf == node.bnf[sl]) & (use == ruse) & _bits_eq(ax, node.ax[sl]) & _bits_eq(ay, node.ay[sl])
            if raw.all():
                seen += len(raw)
                c += 1
                continue
            # where the raw actions differ, compare effects
            idx = np.flatnonzero(~raw)
            hx = node.hx[sl][idx]
            hy = node.hy[sl][idx]
            ex, ey = _effects(hx, hy, ax[idx], ay[idx], T)
            same = (bnf[idx] == node.bnf[sl][idx]) & (use[idx] == ruse[idx]) & \
                _bits_eq(ex, node.ex[sl][idx]) & _bits_eq(ey, node.ey[sl][idx])
            if same.all():
                seen += len(raw)
                c += 1
                continue
            j = int(np.argmin(same))        # the first differing effect among the differing actions
            k = int(idx[j])
            seen += k + 1
            d = a + lo + k
            return d, (int(bnf[k]), bool(use[k]), float(ex[j]), float(ey[j])), seen
        return None, None, seen


_BOUNDS = [0]
while _BOUNDS[-1] < 10 ** 7:
    _BOUNDS.append(_BOUNDS[-1] + min(FIRST_CHUNK << (len(_BOUNDS) - 1), MAX_CHUNK))


def _chunk(c: int) -> tuple[int, int]:
    """Block c's calls [a, b)."""
    return _BOUNDS[c], _BOUNDS[c + 1]


def _chunk_of(i: int) -> int:
    return bisect.bisect_right(_BOUNDS, i) - 1


def _cache_bytes(node: _Node) -> int:
    return sum(nbytes(v) for v in node.cache.values())


def _same(a: float, b: float) -> bool:
    return np.float64(a).view(_I64) == np.float64(b).view(_I64)


def _bits_eq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float).view(_I64) == np.ascontiguousarray(b, dtype=float).view(_I64)


def _effects(hx, hy, tx, ty, T):
    """movement.turn_toward over arrays, with the same operations (so the same
    bits), a zero vector leaving the heading as it is."""
    with np.errstate(all="ignore"):
        zero = (tx == 0.0) & (ty == 0.0)
        n = np.sqrt(tx * tx + ty * ty)
        ux, uy = tx / n, ty / n             # IEEE division, as movement.unit
        det = hx * uy - hy * ux
        c, s = T.cos_t, T.sin_t
        cw = det < mv.TURN_DET
        ccw = det > mv.TURN_DET
        rx = np.where(cw, hx * c + hy * s, hx * c - hy * s)
        ry = np.where(cw, hy * c - hx * s, hx * s + hy * c)
        past = rx * uy - ry * ux
        snap = np.where(cw, past > 0.0, past < 0.0)
        ex = np.where(snap, ux, rx)
        ey = np.where(snap, uy, ry)
        keep = zero | ~(cw | ccw)
        ex = np.where(keep, hx, ex)
        ey = np.where(keep, hy, ey)
    return ex, ey


def _node_at(node: _Node, at: int) -> _Node:
    """The node on node's path that holds call `at` (node itself or an ancestor)."""
    x: _Node | None = node
    while x is not None and at < x.start:
        x = x.parent
    assert x is not None
    return x


def _checkpoint(node: _Node, at: int):
    """The last full state on node's path taken before call `at`."""
    best = None
    limit = at
    x: _Node | None = node
    while x is not None:
        for ck in x.ckpts:
            if ck[1] <= limit and (best is None or ck[0] > best[0]):
                best = ck
        limit = x.start
        x = x.parent
    assert best is not None, "the root holds the state at frame 0"
    return best


class TrajectoryMemo:
    """The memo of one worker, for one game: `run(seed, policy) -> MemoResult`
    or None for a policy it cannot check (then roll it out plainly)."""

    def __init__(self, game, max_mb: float = 2048.0, frames: int | None = None):
        self.game = game
        self.max_bytes = int(max_mb * 2 ** 20)
        self.frames = int(game.spec.frames if frames is None else frames)
        self.seeds: dict[int, _SeedMemo] = {}
        self.plans: dict = {}
        self.bytes = 0
        self.clock = 0
        self.nodes: list[_Node] = []
        self.evicted = 0
        self.fallbacks = 0      # candidates the memo gave up on (raised while checked or simulated)
        T = game.T[game.player_index] if game.player_index >= 0 else None
        self.T = T
        self.env = game.spec.player_template.env(effects=False)

    def plan(self, policy):
        key = policy.text
        got = self.plans.get(key, False)
        if got is False:
            try:
                got = frame_plan(policy.node, self.env, Type.ACTION) if policy.node is not None else None
            except (NotPlannable, DslError, RecursionError):    # its plain rollout will tell
                got = None
            if len(self.plans) >= 4096:
                self.plans.clear()
            self.plans[key] = got
        return got

    def run(self, seed: int, policy) -> MemoResult | None:
        """policy: an engine Policy (its node planned once per text)."""
        if self.T is None:
            return None
        plan = self.plan(policy)
        if plan is None:
            return None
        sm = self.seeds.get(seed)
        if sm is None:
            sm = self.seeds[seed] = _SeedMemo(self, seed)
        try:
            got = sm.run(plan, policy.fn, self.T, self.frames)
        except Exception:   # noqa: BLE001 - a program that raises: its plain rollout says what
            self.fallbacks += 1
            return None
        self.evict()
        return got

    def account(self, b: int) -> None:
        self.bytes += b

    def evict(self) -> None:
        """Down to 3/4 of the budget: the leaf values of the least recently
        used nodes first (cheap to recompute), then the least recently used
        nodes without branches."""
        if self.bytes <= self.max_bytes:
            return
        low = 0.75 * self.max_bytes
        for node in sorted(self.nodes, key=lambda x: x.used):
            if self.bytes <= low:
                return
            if node.cache:
                self.bytes -= _cache_bytes(node)
                node.cache.clear()
        live = sorted((x for x in self.nodes if x.alive and not any(x.children.values())),
                      key=lambda x: x.used)
        for x in live:
            if self.bytes <= low:
                break
            x.alive = False
            self.bytes -= x.nbytes + _cache_bytes(x)
            x.cache.clear()
            self.evicted += 1
            if x.parent is None:
                for sm in self.seeds.values():
                    if sm.root is x:
                        sm.root = None
            else:
                lst = x.parent.children.get(x.start, [])
                if x in lst:
                    lst.remove(x)
                if not lst:
                    x.parent.children.pop(x.start, None)
        self.nodes = [x for x in self.nodes if x.alive]

    def stats(self) -> dict:
        return {"bytes": self.bytes, "nodes": len(self.nodes), "evicted": self.evicted,
                "fallbacks": self.fallbacks}


__all__ = ["MemoResult", "TrajectoryMemo", "NONE"]
