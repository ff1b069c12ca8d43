"""The engine side of a frame in numba (beyond_grid.native.frame) against the
reference engine, bit for bit, on every game.

The reference plays episodes (the three named policies; quick: each game's
first seed, 300 frames, and two episodes with throws, flights and stuns
early on; slow: three seeds, 1000 frames; and a crowd scene: creates until
no tile or no slot is free, hundreds of contacts starting at once, a mass
destroy) with its Sim's frame parts wrapped: each wrapper takes the state
just before the part (from the Sim's own lists, which hold the truth within
a frame), lets the reference run it, takes the state after, and runs the
native kernel on a copy of the state before. The two results must be equal
as bits (float64 by their int64 views; ints, flags and the generator
exactly). The parts: each object's turn and step for the action its
program gave (`act`; checked before its onUse runs), the stun countdown,
the flight pass, the contact flags and the order of the handlers they
start, held items following, queued destroys (object-valued storage
included), creates (setup lines and handlers: slot, random tile and point,
heading, the generator after them), and the player count the episode ends
on. Counters of what the parts did (steps that met something, skipped
turns, flights, held items, freed slots, filled slots) show the episodes
reach each rule. Compared directly, outside any game: create's random tile
and point in each of their branches, the turn at its edges, body gaps and
contacts with boxes every way round (no game has a box collider). And for
each part a kernel a hair off (one ulp, a pair dropped, a reference to the
dead left, a stunned turn taken) is caught and named."""
from __future__ import annotations

import math
import os
from functools import cache

import numpy as np
import pytest

from beyond_grid.engine import NONE, Sim
from beyond_grid.engines import load_game
from beyond_grid.native import frame as NF
from beyond_grid.native import geometry as G
from beyond_grid.native import rng as R
from beyond_grid.state import State

GAMES = sorted(f[:-5] for f in os.listdir(os.path.join(os.path.dirname(__file__), "..", "game_specs"))
               if f.endswith(".yaml"))
PARTS = ("act", "move", "stun", "physics", "contacts", "pairs", "follow", "destroys", "create", "count")
# what the parts did, not only that they ran: a step that did not go the free step's way (a
# wall, a tile or an object in it), a stunned turn skipped, a flight pass or a follow that
# changed anything, a destroy that freed a slot, a create that got one
EVENTS = ("blocked", "stunned", "flew", "held", "freed", "made")
POLICIES = ("reference", "original", "trivial")


def bits_equal(a, b) -> bool:
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


class Snap:
    """The Sim's per-object state, as the native arrays (slots >= n zero)."""

    def __init__(self, sim: Sim):
        n = len(sim.ALIVE)
        cap = sim.state.capacity
        self.n = n
        self.F = np.zeros((9, cap))
        self.I = np.full((4, cap), -1, dtype=np.int64)
        self.I[NF.ISTUN] = 0
        self.alive = np.zeros(cap, dtype=np.bool_)
        if n:
            self.F[:, :n] = [sim.X, sim.Y, sim.Z, sim.HX, sim.HY, sim.VX, sim.VY, sim.VZ, sim.HP]
            self.I[:, :n] = [sim.TPL, sim.STUN, sim.HOLD, sim.EQ]
            self.alive[:n] = sim.ALIVE
        self.contact = sim.contact.copy()

    def diff(self, F, I, alive, n, contact=None) -> str | None:
        """None when the native arrays are the snapshot's, else what differs."""
        if n != self.n:
            return f"n {n} != {self.n}"
        m = self.n
        if not bits_equal(F[:, :m], self.F[:, :m]):
            bad = np.argwhere(F[:, :m].view(np.int64) != self.F[:, :m].view(np.int64))
            r, o = bad[0]
            return f"F[{r}, {o}]: native {F[r, o]!r} reference {self.F[r, o]!r}"
        if not np.array_equal(I[:, :m], self.I[:, :m]):
            return f"I native {I[:, :m].tolist()} reference {self.I[:, :m].tolist()}"
        if not np.array_equal(alive, self.alive):
            return "alive differs"
        if contact is not None and not np.array_equal(contact, self.contact):
            return f"contact differs at {np.argwhere(contact != self.contact)[:4].tolist()}"
        return None


_ACTIVE: list = [None]         # the Checker playing now


class Checker:
    """Wraps one Sim's frame parts and checks each against the native kernels."""

    def __init__(self, game, seed: int):
        self.game = game
        w = game.world(seed)
        self.solid = np.ascontiguousarray(np.asarray(w.solid, dtype=bool))
        nw = G.NativeWorld(self.solid, game.width, game.height, game.radii)
        self.S = NF.statics(game, nw)
        self.counts = dict.fromkeys(PARTS + EVENTS, 0)
        self.failures: list[str] = []
        self.where = "setup"
        self.cur_act: dict | None = None
        self.cur_contacts: dict | None = None
        nslots = max([len(t.defaults) for t in game.T] + [1])
        self.oslots = np.zeros((len(game.T), nslots), dtype=np.bool_)
        for t in game.T:
            for sl in t.object_slots:
                self.oslots[t.index, sl] = True
        for t in game.T:          # onUse and onCollision report when they start (the checks' cut points)
            if t.on_use is not None and not getattr(t.on_use, "_hooked", False):
                t.on_use = self._use_hook(t.on_use)
            if t.on_collision is not None and not getattr(t.on_collision, "_hooked", False):
                t.on_collision = self._collision_hook(t.on_collision)

    def fail(self, part: str, msg: str) -> None:
        self.failures.append(f"{self.where} {part}: {msg}")

    # --- hooks ---------------------------------------------------------------------------------
    # the hooks stay on the (cached) game's templates: they report to the checker playing now
    @staticmethod
    def _use_hook(fn):
        def hook(rt, me, binders):
            self = _ACTIVE[0]
            if self is not None and self.cur_act is not None and self.cur_act.get("post") is None:
                self.cur_act["post"] = Snap(rt)
            return fn(rt, me, binders)
        hook._hooked = True          # type: ignore[attr-defined]
        return hook

    @staticmethod
    def _collision_hook(fn):
        def hook(rt, me, binders):
            self = _ACTIVE[0]
            cur = None if self is None else self.cur_contacts
            if cur is not None:
                if cur["after"] is None:
                    cur["after"] = Snap(rt)
                cur["calls"].append((me, binders[0]))
            return fn(rt, me, binders)
        hook._hooked = True          # type: ignore[attr-defined]
        return hook

    def install(self, sim: Sim) -> None:
        S = self.S
        orig_act, orig_physics, orig_contacts = sim._act, sim._physics, sim._contacts
        orig_follow, orig_destroys, orig_create = sim._follow, sim._destroys, sim.create
        orig_init = sim._init_object
        self.acted: set[int] = set()

        def act(o, T, fn):
            rec: dict = {"post": None}

            def program(rt, me, binders):
                a = fn(rt, me, binders)
                rec["pre"] = Snap(rt)          # after the program: it may draw, create, ...
                rec["action"] = a
                return a

            self.acted.add(o)
            self.cur_act = rec
            orig_act(o, T, program)
            self.cur_act = None
            if rec.get("action") is None:
                return
            post = rec["post"] if rec["post"] is not None else Snap(sim)
            pre = rec["pre"]
            bnf, _use, ax, ay = rec["action"]
            F, I, alive = pre.F.copy(), pre.I.copy(), pre.alive.copy()
            NF.act(F, I, alive, pre.n, S.ft, S.grid, S.any_solid, S.half_w, S.half_h, o, int(bnf),
                   float(ax), float(ay), *NF.move_scratch(len(alive), S.solid))
            self.counts["act"] += 1
            self.counts["move"] += bnf != 0
            if bnf:
                step = S.ft[pre.I[NF.ITPL, o], NF.TSTEP] * bnf
                free = (pre.F[NF.FX, o] + step * post.F[NF.FHX, o], pre.F[NF.FY, o] + step * post.F[NF.FHY, o])
                self.counts["blocked"] += free != (post.F[NF.FX, o], post.F[NF.FY, o])
            d = post.diff(F, I, alive, pre.n)
            if d:
                self.fail("act", f"object {o} action {rec['action']}: {d}")

        def physics():
            pre = Snap(sim)
            orig_physics()
            F, I, alive = pre.F.copy(), pre.I.copy(), pre.alive.copy()
            NF.physics(F, I, alive, pre.n, S.ft, S.half_w, S.half_h)
            self.counts["physics"] += 1
            post = Snap(sim)
            self.counts["flew"] += not bits_equal(post.F, pre.F)
            d = post.diff(F, I, alive, pre.n)
            if d:
                self.fail("physics", d)

        def contacts():
            pre = Snap(sim)
            cur = self.cur_contacts = {"after": None, "calls": []}
            orig_contacts()
            self.cur_contacts = None
            after = cur["after"] if cur["after"] is not None else Snap(sim)
            F, I, alive, contact = pre.F.copy(), pre.I.copy(), pre.alive.copy(), pre.contact.copy()
            pairs = NF.contacts(F, I, alive, contact, pre.n, S.ft)
            self.counts["contacts"] += 1
            self.counts["pairs"] += len(pairs)
            d = after.diff(F, I, alive, pre.n, contact)
            if d:
                self.fail("contacts", d)
            calls = []
            for a, b in pairs.tolist():
                if S.ft[pre.I[NF.ITPL, a], NF.TCOLL]:
                    calls.append((a, b))
                if S.ft[pre.I[NF.ITPL, b], NF.TCOLL]:
                    calls.append((b, a))
            if calls != cur["calls"]:
                self.fail("pairs", f"native handlers {calls} reference {cur['calls']}")

        def follow():
            pre = Snap(sim)
            orig_follow()
            F, I, alive = pre.F.copy(), pre.I.copy(), pre.alive.copy()
            NF.follow(F, I, alive, pre.n, S.ft)
            self.counts["follow"] += 1
            post = Snap(sim)
            self.counts["held"] += not bits_equal(post.F, pre.F)
            d = post.diff(F, I, alive, pre.n)
            if d:
                self.fail("follow", d)

        def destroys():
            pre = Snap(sim)
            pending = np.array(sim.state.pending, dtype=np.int64)
            sto = self.storage(sim)
            orig_destroys()
            I, alive, contact = pre.I.copy(), pre.alive.copy(), pre.contact.copy()
            n = NF.destroys(I, alive, contact, pre.n, pending, sto, self.oslots)
            self.counts["destroys"] += 1
            post = Snap(sim)
            self.counts["freed"] += not np.array_equal(post.alive, pre.alive)
            d = post.diff(pre.F, I, alive, n, contact)
            if d is None and not bits_equal(sto, self.storage(sim)):
                d = "object-valued storage differs"
            if d:
                self.fail("destroys", f"pending {pending.tolist()}: {d}")

        def init_object(o, template, x, y, hx, hy):
            if self.cur_create is not None:
                self.cur_create["init"] = (o, R.from_pcg(sim.state.rng))
            return orig_init(o, template, x, y, hx, hy)

        self.cur_create: dict | None = None

        def create(template):
            pre = Snap(sim)
            g = R.from_pcg(sim.state.rng)
            cur = self.cur_create = {"init": None}
            slot = orig_create(template)
            self.cur_create = None
            F, I, alive, contact = pre.F.copy(), pre.I.copy(), pre.alive.copy(), pre.contact.copy()
            got, n = NF.create(F, I, alive, contact, pre.n, S.ft, S.solid, g, template)
            self.counts["create"] += 1
            self.counts["made"] += slot >= 0
            post = Snap(sim)
            want_g = cur["init"][1] if cur["init"] is not None else R.from_pcg(sim.state.rng)
            d = None if got == slot else f"slot {got} != {slot}"
            if d is None and not np.array_equal(g, want_g):
                d = "the generators part"
            if d is None:
                d = post.diff(F, I, alive, n, contact)
            if d:
                self.fail("create", f"template {template}: {d}")
            return slot

        sim._act = act                          # type: ignore[method-assign]
        sim._physics = physics                  # type: ignore[method-assign]
        sim._contacts = contacts                # type: ignore[method-assign]
        sim._follow = follow                    # type: ignore[method-assign]
        sim._destroys = destroys                # type: ignore[method-assign]
        sim.create = create                     # type: ignore[method-assign]
        sim._init_object = init_object          # type: ignore[method-assign]

    def storage(self, sim: Sim) -> np.ndarray:
        """The object-valued storage slots as the VM encodes them (id in [..., 0])."""
        sto = np.zeros((sim.state.capacity, self.oslots.shape[1], 2))
        for o, vals in enumerate(sim.storage[:len(sim.ALIVE)]):
            if vals is None or not sim.ALIVE[o]:
                continue
            for sl in self.game.T[sim.TPL[o]].object_slots:
                sto[o, sl, 0] = float(vals[sl])
        return sto

    def frame_start(self, sim: Sim) -> None:
        self.start = Snap(sim)
        self.acted = set()

    def frame_end(self, sim: Sim) -> None:
        """The stun countdown (which objects with a program took their turn,
        from the stun counts the frame began with: no game stuns an object
        before its turn in the frame) and the player count."""
        pre = self.start
        I = pre.I.copy()
        for o in range(pre.n):
            if not pre.alive[o]:
                continue
            t = int(pre.I[NF.ITPL, o])
            if sim.scripts[t] is None and not (t == self.game.player_index and sim.policy is not None):
                continue
            turn = bool(NF.stun_tick(I, o))
            self.counts["stun"] += 1
            self.counts["stunned"] += not turn
            if turn != (o in self.acted):
                self.fail("stun", f"object {o}: native turn {turn}, reference {o in self.acted}")
        post = Snap(sim)
        got = NF.player_count(post.I, post.alive, post.n, self.game.player_index)
        self.counts["count"] += 1
        if got != sim.player_count():
            self.fail("count", f"{got} != {sim.player_count()}")


@cache
def fresh_game(name):
    return load_game(name, engine="pybullet")      # the reference, whose frame parts are checked


def play(name: str, policy: str, seed: int, frames: int) -> Checker:
    """An episode of the reference with every frame part checked."""
    NF.ensure_compiled()
    game = fresh_game(name)
    chk = Checker(game, seed)
    _ACTIVE[0] = chk
    # the initial state as Game.initial_state builds it, with the setup lines' creates checked
    lv = game.level(seed)
    st = State(seed, np.asarray(lv.surface), world=game.world(seed), level=lv, rng=lv.generator())
    sim = Sim(game, st)
    chk.install(sim)
    for fn in game.setup:
        if fn is not None:
            fn(sim, NONE, ())
    if st.pending:
        sim._destroys()
    sim.flush()
    assert st.same_as(game.initial_state(seed)), "the recorded setup left another state"
    ep = game.episode(seed, game.spec.named_policy(policy), state=st)
    sim = ep.sim
    chk.install(sim)
    for f in range(frames):
        if ep.done:
            break
        chk.where = f"{name} {policy} seed {seed} frame {f + 1}"
        chk.frame_start(sim)
        ep.step()
        chk.frame_end(sim)
        if len(chk.failures) > 5:
            break
    return chk


def check(name: str, policies, seeds, frames: int) -> dict:
    total = dict.fromkeys(PARTS + EVENTS, 0)
    for policy in policies:
        for seed in seeds:
            chk = play(name, policy, seed, frames)
            assert not chk.failures, "\n".join(chk.failures[:5])
            for k, v in chk.counts.items():
                total[k] += v
    # every game moves into something, counts its players and creates in setup; a game with
    # onCollision starts contacts; the flight pass runs in the games that throw
    for k in ("act", "move", "blocked", "count", "create", "made"):
        assert total[k] > 0, (k, total)
    game = fresh_game(name)
    if game.spec.uses_physics:
        assert total["physics"] > 0, total
    if any(t.on_collision is not None for t in game.T):
        assert total["contacts"] > 0 and total["pairs"] > 0, total
    return total


@pytest.mark.parametrize("name", GAMES)
def test_frame_parts_bit_for_bit(name):
    """Every game, the named policies on its first seed, 300 frames (~0.5 s a game)."""
    check(name, POLICIES, fresh_game(name).spec.seeds[:1], 300)


# episodes in which things are thrown (stunning the thrower), fly and are held early on
THROWS = (("football", "trivial", 4, 160), ("dodgeball", "reference", 5, 260))


@pytest.mark.parametrize("name, policy, seed, frames", THROWS)
def test_throws_flights_and_stuns(name, policy, seed, frames):
    chk = play(name, policy, seed, frames)
    assert not chk.failures, "\n".join(chk.failures[:5])
    for k in ("stunned", "flew", "held"):
        assert chk.counts[k] > 0, (k, chk.counts)


# --- what the episodes rarely reach -----------------------------------------------------------------

def test_random_tile_and_point_in_every_branch():
    """create's tile and point against beyond_grid.level's, with the
    generator after them, on grids wide and tall, with solid tiles and
    centres anywhere (outside the arena, on tile edges, on solid tiles):
    every tile taken, more than 3/4 taken (a pick from the free list), the
    20 tries, and the reservoir after 20 misses (seeds searched for)."""
    from beyond_grid import level as lvl
    from beyond_grid.rng import PCG32

    NF.ensure_compiled()
    rs = np.random.default_rng(7)
    branches = dict.fromkeys(("full", "pick", "tries", "reservoir"), 0)

    def case(solid, xs, ys, seed, size):
        H, W = solid.shape
        n = len(xs)
        F = np.zeros((9, max(n, 1)))
        F[NF.FX, :n] = xs
        F[NF.FY, :n] = ys
        alive = np.ones(max(n, 1), dtype=np.bool_)
        alive[n:] = False
        gen = PCG32(seed)
        g = R.from_pcg(gen)
        occupied = [lvl.tile_index(x, y, W, H) for x, y in zip(xs, ys)]
        n_taken = len(set(occupied)) + int(solid.sum())
        if n_taken >= solid.size:
            kind = "full"
        elif n_taken > 0.75 * solid.size:
            kind = "pick"
        else:
            taken = solid.reshape(-1).copy()
            taken[occupied] = True
            probe = gen.copy()
            kind = "reservoir" if all(taken[probe.next_int(solid.size)] for _ in range(20)) else "tries"
        branches[kind] += 1
        want = lvl.random_tile(solid, occupied, gen)
        got = NF.random_tile(solid, F, alive, n, g)
        assert got == (-1 if want is None else want), (kind, got, want)
        if want is not None:
            wx, wy = lvl.point_in_tile(want, W, H, size, gen)
            gx, gy = NF.point_in_tile(got, W, H, size[0], size[1], g)
            assert bits_equal([gx, gy], [wx, wy]), (kind, (gx, gy), (wx, wy))
        assert np.array_equal(g, R.from_pcg(gen)), kind
        return kind

    for H, W in ((9, 9), (5, 12), (16, 7), (1, 1)):
        for _ in range(150):
            solid = rs.random((H, W)) < rs.choice([0.0, 0.2, 0.5])
            k = int(rs.integers(0, H * W + 3))
            xs = rs.uniform(-0.5 * W - 1.0, 0.5 * W + 1.0, k)
            ys = rs.uniform(-0.5 * H - 1.0, 0.5 * H + 1.0, k)
            edge = rs.random(k) < 0.3                       # some centres exactly on a tile's edge
            xs[edge] = np.round(xs[edge]) - (0.5 * W) % 1.0
            size = (float(rs.choice([0.3, 0.8, 1.0, 1.5])), float(rs.choice([0.5, 0.9, 2.0])))
            case(solid, xs, ys, int(rs.integers(0, 2 ** 63)), size)
    # the reservoir: 3/4 of a 4 x 4 grid taken by centres, seeds whose 20 tries all miss
    solid = np.zeros((4, 4), dtype=bool)
    xs = np.array([j - 1.5 for j in range(4)] * 3)
    ys = np.repeat([-1.5, -0.5, 0.5], 4)
    seed = 0
    while branches["reservoir"] < 5 and seed < 100_000:
        case(solid, xs, ys, seed, (0.5, 0.5))
        seed += 1
    assert min(branches.values()) > 0, branches


def test_turn_toward_at_its_edges():
    """The turn against movement.turn_toward, bit for bit: targets tiny
    enough that their length underflows (an infinite or NaN unit), exactly
    behind, a hair either side of the clockwise threshold, snapping onto the
    target, headings not of unit length."""
    from beyond_grid import movement as mv

    rs = np.random.default_rng(3)
    cases = [(1.0, 0.0, -1.0, 0.0), (1.0, 0.0, 1e-170, 0.0), (1.0, 0.0, 0.0, -1e-170),
             (0.6, 0.8, 1e-170, 1e-170), (1.0, 0.0, 5e-324, 0.0), (0.0, 1.0, -1e-300, 2e-300),
             (1.0, 0.0, 1.0, 0.0005), (1.0, 0.0, 1.0, float(np.nextafter(0.0005, 1.0))),
             (1.0, 0.0, 1.0, float(np.nextafter(0.0005, 0.0))), (1.0, 0.0, 1.0, -0.0005),
             (1.0, 0.0, 1.0, 1e-3), (1.0, 0.0, 1.0, -1e-3), (1.0, 0.0, math.inf, 1.0)]
    for _ in range(3000):
        a, b = rs.uniform(0.0, 2.0 * math.pi, 2)
        h = rs.choice([1.0, 1.0 + 1e-12, 0.999])
        cases.append((h * math.cos(a), h * math.sin(a), *(rs.choice([1.0, 1e-9, 1e-160, 40.0]) *
                                                          np.array([math.cos(b), math.sin(b)]))))
    for hx, hy, tx, ty in cases:
        for cos_a, sin_a in ((math.cos(0.05), math.sin(0.05)), (math.cos(0.1), math.sin(0.1)), (1.0, 0.0)):
            want = mv.turn_toward(hx, hy, tx, ty, cos_a, sin_a)
            got = NF.turn_toward(hx, hy, tx, ty, cos_a, sin_a)
            assert bits_equal(got, want), ((hx, hy, tx, ty, cos_a), got, want)


class _Bodies:
    """Just enough of a Sim for Sim.body_gap and Sim._contacts: templates,
    positions, holders, contact flags, handlers that record their calls."""

    def __init__(self, templates, tpl, xs, ys, hold, cap):
        from beyond_grid.engine import TemplateInfo

        self.T = [TemplateInfo(index=k, name=f"t{k}", r=r, box=box, hx=0.5 * sx, hy=0.5 * sy, size_x=sx,
                               size_y=sy, size_z=0.5, speed=1.0, passable=False, blocks=False, hp=1.0)
                  for k, (box, r, sx, sy, _) in enumerate(templates)]
        self.calls: list = []
        for t, (*_, coll) in zip(self.T, templates):
            if coll:
                t.on_collision = self._record
        self.game = type("G", (), {"bounds": [t.bound for t in self.T]})()
        self.reach_pad = 0.5                 # frame_table(self): stands in for the game too
        self.TPL, self.X, self.Y, self.HOLD = list(tpl), list(xs), list(ys), list(hold)
        self._objs = tuple(range(len(tpl)))
        self._colliders = tuple(o for o in self._objs if self.T[tpl[o]].on_collision is not None)
        self._events = None
        self.contact = np.zeros((cap, cap), dtype=bool)

    def _record(self, rt, me, binders):
        self.calls.append((me, binders[0]))

    def body_gap(self, a, b):
        return Sim.body_gap(self, a, b)      # type: ignore[arg-type]

    def arrays(self, cap):
        F = np.zeros((9, cap))
        I = np.full((4, cap), -1, dtype=np.int64)
        alive = np.zeros(cap, dtype=np.bool_)
        n = len(self.TPL)
        F[NF.FX, :n] = self.X
        F[NF.FY, :n] = self.Y
        I[NF.ITPL, :n] = self.TPL
        I[NF.IHOLD, :n] = self.HOLD
        alive[:n] = True
        return F, I, alive, n


def test_body_gaps_and_contacts_with_boxes():
    """Discs and boxes every way round (box against box, a box collider
    against a disc: no game has those), near touching, held objects left
    out, flags kept and re-armed over a sequence of moves: the gaps as
    Sim.body_gap's bits, the flags and the handlers' order as
    Sim._contacts'."""
    rs = np.random.default_rng(11)
    # (box, r, size x, size y, has onCollision)
    templates = [(False, 0.2, 0.4, 0.4, True), (True, 0.55, 0.4, 1.8, True), (True, 0.3, 0.6, 0.6, False),
                 (False, 0.25, 0.5, 0.5, False)]
    cap = 24
    seen = dict.fromkeys(("started", "stopped", "box-box", "box-disc"), 0)
    for trial in range(40):
        k = int(rs.integers(2, cap))
        tpl = rs.integers(0, len(templates), k).tolist()
        hold = np.where(rs.random(k) < 0.1, 0, -1).tolist()
        xs = rs.uniform(-1.5, 1.5, k)
        ys = rs.uniform(-1.5, 1.5, k)
        sim = _Bodies(templates, tpl, xs, ys, hold, cap)
        ft = NF.frame_table(sim)
        F, I, alive, n = sim.arrays(cap)
        for a in range(n):
            for b in range(n):
                if a != b:
                    assert bits_equal(NF.body_gap(F, I, ft, a, b), sim.body_gap(a, b)), (trial, a, b)
        contact = sim.contact.copy()
        for _ in range(6):                    # move a little and check again: flags start, stay, stop
            sim.calls.clear()
            Sim._contacts(sim)                # type: ignore[arg-type]
            F, I, alive, n = sim.arrays(cap)
            before = contact.copy()
            pairs = NF.contacts(F, I, alive, contact, n, ft)
            assert np.array_equal(contact, sim.contact), trial
            seen["started"] += len(pairs)
            seen["stopped"] += int((before & ~contact).sum())
            for a, b in pairs.tolist():
                boxes = [templates[sim.TPL[o]][0] for o in (a, b)]
                seen["box-box"] += all(boxes)
                seen["box-disc"] += boxes[0] != boxes[1]
            calls = [c for a, b in pairs.tolist() for c in ((a, b), (b, a))
                     if sim.T[sim.TPL[c[0]]].on_collision is not None]
            assert calls == sim.calls, (trial, calls, sim.calls)
            sim.X = (np.array(sim.X) + rs.normal(0.0, 0.05, n)).tolist()
            sim.Y = (np.array(sim.Y) + rs.normal(0.0, 0.05, n)).tolist()
    assert min(seen.values()) > 0, seen


def test_a_crowd():
    """Creates until no tile is free (chase: 81 tiles) and until no slot is
    (seek: 128 slots, 196 free tiles), every one checked; then all of
    chase's buttons on one spot (hundreds of pairs starting at once, in the
    handlers' order) and all of them destroyed at once (n shrinks)."""
    NF.ensure_compiled()
    for name, template, full in (("chase", "Button", "tiles"), ("seek", "Cheese", "slots")):
        game = fresh_game(name)
        seed = game.spec.seeds[0]
        chk = Checker(game, seed)
        _ACTIVE[0] = chk
        sim = game.episode(seed, game.spec.named_policy("reference")).sim
        chk.install(sim)
        chk.where = f"{name} crowd"
        t = game.spec.template_names.index(template)
        made = []
        while len(made) < 200:
            o = sim.create(t)
            if o < 0:
                break
            made.append(o)
        assert not chk.failures, "\n".join(chk.failures[:5])
        if full == "slots":
            assert len(sim.ALIVE) == sim.state.capacity and all(sim.ALIVE)
            continue
        assert sum(sim.ALIVE) == 81 and len(made) > 70
        for o in made:
            sim.set_position(o, 0.25, -0.5)
        sim._contacts()
        assert chk.counts["pairs"] > 16 * 16, chk.counts
        for o in made:
            sim.destroy(o)
        sim._destroys()
        assert chk.counts["freed"] == 1 and len(sim.ALIVE) == min(made), chk.counts
        assert not chk.failures, "\n".join(chk.failures[:5])


@pytest.mark.slow
@pytest.mark.parametrize("name", GAMES)
def test_frame_parts_bit_for_bit_long(name):
    """Three seeds, 1000 frames (~60 s for every game on one core)."""
    check(name, POLICIES, fresh_game(name).spec.seeds[:3], 1000)


# --- the checker catches a wrong kernel ------------------------------------------------------------

def _ulp(a, idx) -> None:
    a[idx] = np.nextafter(a[idx], np.inf)


def _wrong_act(real):
    def act(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, bnf, ax, ay, ob, hits):
        real(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, bnf, ax, ay, ob, hits)
        if bnf:
            _ulp(F, (NF.FX, o))            # a step one ulp off
    return act


def _wrong_stun(real):
    def stun_tick(I, o):
        real(I, o)
        return True                        # a stunned object takes its turn
    return stun_tick


def _wrong_physics(real):
    def physics(F, I, alive, n, ft, half_w, half_h):
        before = F.copy()
        real(F, I, alive, n, ft, half_w, half_h)
        moved = np.argwhere(F.view(np.int64) != before.view(np.int64))
        if len(moved):
            _ulp(F, tuple(moved[0]))       # the first field the pass changed, one ulp off
    return physics


def _wrong_contacts(real):
    def contacts(F, I, alive, contact, n, ft):
        return real(F, I, alive, contact, n, ft)[:-1]     # the last pair's handlers not run
    return contacts


def _wrong_follow(real):
    def follow(F, I, alive, n, ft):
        real(F, I, alive, n, ft)
        for h in range(n):
            if alive[h] and I[NF.IEQ, h] >= 0:
                _ulp(F, (NF.FZ, I[NF.IEQ, h]))   # a held item's height one ulp off
                break
    return follow


def _wrong_destroys(real):
    def destroys(I, alive, contact, n, pending, sto, oslots):
        before = sto.copy()
        m = real(I, alive, contact, n, pending, sto, oslots)
        for k in np.flatnonzero(alive):
            cleared = np.flatnonzero(sto[k, :, 0] != before[k, :, 0])
            if len(cleared):
                sto[k, cleared[0], 0] = before[k, cleared[0], 0]   # one reference to the dead left
                break
        return m
    return destroys


def _wrong_create(real):
    def create(F, I, alive, contact, n, ft, solid, g, t):
        slot, m = real(F, I, alive, contact, n, ft, solid, g, t)
        if slot >= 0:
            _ulp(F, (NF.FHX, slot))        # the drawn heading one ulp off
        return slot, m
    return create


def _wrong_count(real):
    def player_count(I, alive, n, player):
        return real(I, alive, n, player) + 1
    return player_count


# (kernel, its wrong version, the part the checker must name, an episode where it matters)
WRONG = (
    ("act", _wrong_act, "act", ("chase", "reference", None, 5)),
    ("stun_tick", _wrong_stun, "stun", ("football", "trivial", 4, 160)),
    ("physics", _wrong_physics, "physics", ("football", "trivial", 4, 160)),
    ("contacts", _wrong_contacts, "pairs", ("seek", "reference", None, 150)),
    ("follow", _wrong_follow, "follow", ("football", "trivial", 4, 160)),
    ("destroys", _wrong_destroys, "destroys", ("mousecats", "trivial", None, 150)),
    ("create", _wrong_create, "create", ("chase", "reference", None, 1)),
    ("player_count", _wrong_count, "count", ("chase", "reference", None, 1)),
)


@pytest.mark.parametrize("kernel, wrong, part, episode", WRONG, ids=[w[0] for w in WRONG])
def test_the_checker_sees_a_wrong_kernel(monkeypatch, kernel, wrong, part, episode):
    """Each part's check fails on a kernel a hair off (one ulp, one pair, one
    reference, one turn, one count), named as that part."""
    name, policy, seed, frames = episode
    monkeypatch.setattr(NF, kernel, wrong(getattr(NF, kernel)))
    chk = play(name, policy, fresh_game(name).spec.seeds[0] if seed is None else seed, frames)
    assert chk.failures, "a wrong kernel went unseen"
    assert chk.failures[0].split(": ", 1)[0].rsplit(" ", 1)[1] == part, chk.failures[0]
