"""The engine side of a frame, reference (`beyond_grid.engine.Sim`'s methods)
against native (`beyond_grid.native.frame`'s numba kernels), in one run.

    python benchmarks/frame.py [--games Hide,Seek] [--frames 300] [--repeats 7] [--min-calls 200] [--chunk 50]

Per game, an episode of its reference policy on its first seed (`--frames`
frames, fewer where it ends) is played by the reference engine with its
frame parts wrapped, as tests/test_native_frame.py does: each wrapper
records the state just before the part (the Sim's own lists, which hold the
truth within a frame) and lets the reference run it. The parts timed:

* `act`: one object's turn and step for the action its program gave
  (`Sim._act` / `frame.act`), one call per object and frame that acted;
* `physics`: the flight pass (games with `uses_physics`);
* `contacts`: the contact flags and the pairs that start touching (games
  where a template has onCollision);
* `follow`: held items follow their holders (every frame);
* `destroys`: the queued destroys (frames that queued any: few; a part with
  fewer than `--min-calls` recorded calls is timed on copies of them, cycled).

Each recorded call is then replayed on its own copy of the state before it:
the reference as the Sim method on a fresh `Sim` over that state, the
native kernel on copies of the State's arrays (F = State._f, I = State._i,
alive, contact; destroys' object-valued storage as the VM encodes it).
First the results are checked equal (floats as bits, ints, flags, the
handlers' pairs in order, the new n), then each is timed over all its
calls, the garbage collector off (as timeit does). The reference and the
native calls from Python are timed in chunks of `--chunk` calls (tens to
hundreds of us), each chunk's fastest of `--repeats` passes, summed: on a
loaded machine a long pass is more often cut by another process, which
would charge the slower side more. The numba loop runs all the calls in
one pass (a few ms at most), fastest of 3 x `--repeats` passes.

* reference: `sim._act(o, T, program)` etc. What it includes besides the
  part: the method call from Python; for `act` one call of a Python
  function returning the recorded action (the program's place; 0.03 us
  by timeit here) with `use` false (onUse is DSL, not the engine's); for
  `contacts` the onCollision handlers replaced by a Python no-op (the
  handlers are DSL), called once per pair per handler as the reference
  does.
* native py: the kernel called from Python on prepared arguments: numba's
  dispatch, argument type checks and unboxing are included (the first
  line's `dispatch`: an empty kernel taking act's 13 arguments).
* native nb: the same kernel called in a loop inside numba (no dispatch):
  what a native frame loop would pay. The loop reads each call's arrays
  from a batch, its own state per call, so it runs colder in cache than a
  frame loop over one state would; to keep that small the batch holds only
  the first m slots of each array, m the part's largest n (F (9, m),
  contact (m, m), ...: the five kernels read no slot at or above n; with
  the State's full 128 slots act's loop measured 4-10% slower).

The first line also gives two floors: `dispatch`, an empty kernel taking
act's 13 arguments called from Python, and `act in numba`, act called in a
numba loop on one state's (hot) arrays with nothing to do (bnf 0, no turn)
and for a free step forward and back (no blocker, no tile near): a kernel
that is not inlined increfs and decrefs its array arguments (numba's NRT),
and act calls move_object, which is another such call.

Not in the parts' figures (the whole frame, below, has all but the last):
the program or script that chose the action, the sensors, onFrame, onUse,
the onCollision handlers' bodies, creates, the stun countdown and player
count (the kernels exist; not timed here), the frame loop itself and
`Sim.flush`; the building of each call's state and arguments (outside the
timed loops). Columns: calls (recorded),
us per call for reference / native py / native nb, and reference / native.
The `frame` row per game: the timed parts' sum per frame (calls per frame x
us per call), and beside it the reference's whole frame (`Episode.step` on
the same episode, nothing wrapped: programs, scripts, handlers, the Python
frame loop; each frame timed alone, its fastest of `--repeats` episodes)
and the timed parts' share of it. The last lines: the median ratio over
games, per part and for the frame row, and the median share.
"""
from __future__ import annotations

import argparse
import gc
import math
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid.engine import Sim  # noqa: E402
from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.native import frame as NF  # noqa: E402
from beyond_grid.native import geometry as G  # noqa: E402
from beyond_grid.registry import game_names  # noqa: E402

PARTS = ("act", "physics", "contacts", "follow", "destroys")


# --- the native loops (no dispatch per call) -----------------------------------------------------

@njit
def _nb_act(Fs, Is, As, ns, ft, grid, any_solid, hw, hh, os_, bnf, ax, ay, ob, hits):
    for k in range(Fs.shape[0]):
        NF.act(Fs[k], Is[k], As[k], ns[k], ft, grid, any_solid, hw, hh, os_[k], bnf[k], ax[k], ay[k], ob, hits)
    return 0


@njit
def _nb_physics(Fs, Is, As, ns, ft, hw, hh):
    for k in range(Fs.shape[0]):
        NF.physics(Fs[k], Is[k], As[k], ns[k], ft, hw, hh)
    return 0


@njit
def _nb_contacts(Fs, Is, As, Cs, ns, ft):
    m = 0
    for k in range(Fs.shape[0]):
        m += NF.contacts(Fs[k], Is[k], As[k], Cs[k], ns[k], ft).shape[0]
    return m


@njit
def _nb_follow(Fs, Is, As, ns, ft):
    for k in range(Fs.shape[0]):
        NF.follow(Fs[k], Is[k], As[k], ns[k], ft)
    return 0


@njit
def _nb_destroys(Is, As, Cs, ns, P, plen, STO, oslots):
    m = 0
    for k in range(Is.shape[0]):
        m += NF.destroys(Is[k], As[k], Cs[k], ns[k], P[k, :plen[k]], STO[k], oslots)
    return m


@njit
def _nb_act_floor(F, I, alive, n, ft, grid, any_solid, hw, hh, o, bnf, reps, ob, hits):
    for _ in range(reps):
        NF.act(F, I, alive, n, ft, grid, any_solid, hw, hh, o, bnf, 0.0, 0.0, ob, hits)
        NF.act(F, I, alive, n, ft, grid, any_solid, hw, hh, o, -bnf, 0.0, 0.0, ob, hits)
    return F[NF.FX, o]


@njit
def _empty13(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, bnf, ax, ay):
    return None


# --- recording ------------------------------------------------------------------------------------

def freeze(sim: Sim):
    """A copy of the sim's state as it stands within the frame (positions
    and headings from the lists, which run ahead of the arrays)."""
    st = sim.state.copy()
    n = st.n
    if n:
        st.x[:n] = sim.X
        st.y[:n] = sim.Y
        st.hx[:n] = sim.HX
        st.hy[:n] = sim.HY
    return st


def record(game, frames: int):
    """An episode of the reference policy, first seed: per part, the state
    before each call (act: and the object, its template and the action)."""
    seed = game.spec.seeds[0]
    ep = game.episode(seed, game.spec.named_policy("reference"))
    sim = ep.sim
    calls: dict[str, list] = {p: [] for p in PARTS}
    orig = {p: getattr(sim, "_" + p) for p in PARTS}

    def act(o, T, fn):
        got = []

        def program(rt, me, binders):
            a = fn(rt, me, binders)
            if a is not None:
                got.append((freeze(rt), a))
            return a

        orig["act"](o, T, program)
        if got:
            calls["act"].append((got[0][0], o, T.index, got[0][1]))

    def wrap(part):
        def run():
            calls[part].append(freeze(sim))
            orig[part]()
        return run

    sim._act = act                                  # type: ignore[method-assign]
    for p in PARTS[1:]:
        setattr(sim, "_" + p, wrap(p))
    played = 0
    while played < frames and not ep.done:
        ep.step()
        played += 1
    return seed, played, calls


# --- comparing ------------------------------------------------------------------------------------

def lists_as_arrays(sim: Sim, cap: int):
    """The Sim's lists as the native arrays ([:, :n]; n)."""
    n = len(sim.ALIVE)
    F = np.zeros((9, n))
    I = np.zeros((4, n), dtype=np.int64)
    if n:
        F[:] = [sim.X, sim.Y, sim.Z, sim.HX, sim.HY, sim.VX, sim.VY, sim.VZ, sim.HP]
        I[:] = [sim.TPL, sim.STUN, sim.HOLD, sim.EQ]
    return F, I, np.array(sim.ALIVE, dtype=np.bool_), n


def differs(sim: Sim, F, I, alive, n, contact=None) -> str | None:
    rF, rI, ralive, rn = lists_as_arrays(sim, F.shape[1])
    if n != rn:
        return f"n native {n} reference {rn}"
    if not np.array_equal(F[:, :n].view(np.int64), rF.view(np.int64)):
        return "F differs"
    if not np.array_equal(I[:, :n], rI):
        return "I differs"
    if not np.array_equal(alive[:n], ralive) or alive[n:].any():
        return "alive differs"
    if contact is not None and not np.array_equal(contact, sim.contact):
        return "contact flags differ"
    return None


def storage(game, sim: Sim, cap: int, oslots) -> np.ndarray:
    """Object-valued storage slots as the VM encodes them (an id in [..., 0])."""
    sto = np.zeros((cap, oslots.shape[1], 2))
    for o, vals in enumerate(sim.storage[:len(sim.ALIVE)]):
        if vals is None or not sim.ALIVE[o]:
            continue
        for sl in game.T[sim.TPL[o]].object_slots:
            sto[o, sl, 0] = float(vals[sl])
    return sto


# --- timing ---------------------------------------------------------------------------------------

def _timed(run, cases) -> float:
    gc.disable()
    try:
        t = time.perf_counter()
        run(cases)
        return time.perf_counter() - t
    finally:
        gc.enable()


class Part:
    """One part's recorded calls, and how to replay them three ways."""

    def __init__(self, name, game, statics, oslots, records, min_calls):
        self.name, self.game, self.S, self.oslots = name, game, statics, oslots
        self.recorded = len(records)
        reps = max(1, math.ceil(min_calls / max(1, len(records))))
        self.records = (records * reps) if records else []
        self.n = len(self.records)
        cap = max((len(self.state(r).alive) for r in self.records), default=1)
        self.move_scratch = NF.move_scratch(cap, statics.solid)

    def state(self, rec):
        return rec[0] if self.name == "act" else rec

    # the reference: fresh Sims, one per call
    def ref_cases(self):
        game = self.game
        out = []
        for rec in self.records:
            sim = Sim(game, self.state(rec).copy())
            if self.name == "act":
                _st, o, t, (bnf, _use, ax, ay) = rec
                a = (bnf, False, ax, ay)
                out.append((sim, o, game.T[t], lambda rt, me, binders, a=a: a))
            else:
                out.append(sim)
        return out

    def run_ref(self, cases) -> None:
        name = self.name
        if name == "act":
            for sim, o, T, prog in cases:
                sim._act(o, T, prog)
        elif name == "physics":
            for sim in cases:
                sim._physics()
        elif name == "contacts":
            for sim in cases:
                sim._contacts()
        elif name == "follow":
            for sim in cases:
                sim._follow()
        else:
            for sim in cases:
                sim._destroys()

    # native from Python: prepared argument tuples, fresh arrays per call
    def py_cases(self):
        S = self.S
        out = []
        for rec in self.records:
            st = self.state(rec)
            F, I, alive, n = st._f.copy(), st._i.copy(), st.alive.copy(), st.n
            if self.name == "act":
                _st, o, _t, (bnf, _use, ax, ay) = rec
                out.append((F, I, alive, n, S.ft, S.grid, S.any_solid, S.half_w, S.half_h, o, int(bnf),
                            float(ax), float(ay), *self.move_scratch))
            elif self.name == "physics":
                out.append((F, I, alive, n, S.ft, S.half_w, S.half_h))
            elif self.name == "contacts":
                out.append((F, I, alive, st.contact.copy(), n, S.ft))
            elif self.name == "follow":
                out.append((F, I, alive, n, S.ft))
            else:
                sim = Sim(self.game, st.copy())
                sto = storage(self.game, sim, st.capacity, self.oslots)
                out.append((I, alive, st.contact.copy(), n, np.array(st.pending, dtype=np.int64), sto,
                            self.oslots))
        return out

    def kernel(self):
        return getattr(NF, self.name)

    def run_py(self, cases) -> None:
        fn = self.kernel()
        for a in cases:
            fn(*a)

    # native in numba: the same arguments stacked into batches
    def nb_batch(self, py):
        """The calls' arguments stacked, each array cut to the part's largest
        n (the kernels read no slot at or above n: see the module's note)."""
        S = self.S
        name = self.name
        m = max([a[4] if name == "contacts" else a[3] for a in py] + [1])

        def stack(k, square=False):
            return np.stack([a[k][:m, :m] if square else a[k][..., :m] if a[k].ndim < 3 else a[k][:m]
                             for a in py])

        if name == "destroys":
            P = np.full((len(py), max([len(a[4]) for a in py] + [1])), -1, dtype=np.int64)
            plen = np.array([len(a[4]) for a in py], dtype=np.int64)
            for k, a in enumerate(py):
                P[k, :len(a[4])] = a[4]
            return (stack(0), stack(1), stack(2, square=True), np.array([a[3] for a in py], dtype=np.int64), P,
                    plen, stack(5), self.oslots)
        Fs, Is, As = stack(0), stack(1), stack(2)
        if name == "contacts":
            return Fs, Is, As, stack(3, square=True), np.array([a[4] for a in py], dtype=np.int64), S.ft
        ns = np.array([a[3] for a in py], dtype=np.int64)
        if name == "act":
            return (Fs, Is, As, ns, S.ft, S.grid, S.any_solid, S.half_w, S.half_h,
                    np.array([a[9] for a in py], dtype=np.int64), np.array([a[10] for a in py], dtype=np.int64),
                    np.array([a[11] for a in py]), np.array([a[12] for a in py]), *self.move_scratch)
        if name == "physics":
            return Fs, Is, As, ns, S.ft, S.half_w, S.half_h
        return Fs, Is, As, ns, S.ft

    def nb_loop(self):
        return {"act": _nb_act, "physics": _nb_physics, "contacts": _nb_contacts, "follow": _nb_follow,
                "destroys": _nb_destroys}[self.name]

    # --- values first ---------------------------------------------------------------------------
    def check(self) -> str | None:
        """Reference and native on every recorded call (cycled copies
        aside): equal results; the numba loop's results equal the calls'."""
        name = self.name
        game = self.game
        recs = self.records[:self.recorded]
        # the reference, with onCollision handlers recording their calls
        calls: list = []
        saved = self.patch_handlers(lambda rt, me, binders: calls.append((me, binders[0])))
        try:
            ref = []
            for rec in recs:
                sim = Sim(game, self.state(rec).copy())
                if name == "act":
                    _st, o, t, (bnf, _use, ax, ay) = rec
                    a = (bnf, False, ax, ay)
                    sim._act(o, game.T[t], lambda rt, me, binders, a=a: a)
                    ref.append((sim, None))
                else:
                    calls.clear()
                    getattr(sim, "_" + name)()
                    ref.append((sim, list(calls)))
        finally:
            self.restore_handlers(saved)
        saved_records = self.records
        self.records = recs
        try:
            py = self.py_cases()
        finally:
            self.records = saved_records
        fn = self.kernel()
        S = self.S
        for k, ((sim, hcalls), a) in enumerate(zip(ref, py)):
            out = fn(*a)
            if name == "destroys":
                I, alive, contact, _n, _p, sto, _o = a
                d = differs(sim, np.asarray(self.state(recs[k])._f), I, alive, out, contact)
                if d is None and not np.array_equal(sto, storage(game, sim, sto.shape[0], self.oslots)):
                    d = "object-valued storage differs"
            else:
                F, I, alive = a[0], a[1], a[2]
                n = a[3] if name != "contacts" else a[4]
                d = differs(sim, F, I, alive, n, a[3] if name == "contacts" else None)
                if d is None and name == "contacts":
                    mine = [c for p, q in out.tolist() for c in ((p, q), (q, p))
                            if S.ft[I[NF.ITPL, c[0]], NF.TCOLL]]
                    if mine != hcalls:
                        d = f"handlers native {mine} reference {hcalls}"
            if d:
                return f"{name} call {k}: {d}"
        # the loop in numba: the same results as the calls from Python
        self.records = recs
        try:
            fresh = self.py_cases()
        finally:
            self.records = saved_records
        batch = self.nb_batch(fresh)
        self.nb_loop()(*batch)
        m = batch[0].shape[-1]
        cut = [(0, False), (1, False), (2, True)] if name == "destroys" else [(0, False), (1, False), (2, False)]
        for (k, square), g in zip(cut, batch[:3]):
            w = np.stack([a[k][:m, :m] if square else a[k][..., :m] for a in py])
            if not np.array_equal(np.ascontiguousarray(g).view(np.uint8), np.ascontiguousarray(w).view(np.uint8)):
                return f"{name}: the numba loop's results differ from the calls'"
        if name == "destroys" and not np.array_equal(batch[6], np.stack([a[5][:m] for a in py])):
            return "destroys: the numba loop's storage differs from the calls'"
        return None

    def patch_handlers(self, fn):
        saved = []
        for t in self.game.T:
            if t.on_collision is not None:
                saved.append((t, t.on_collision))
                t.on_collision = fn
        return saved

    @staticmethod
    def restore_handlers(saved) -> None:
        for t, h in saved:
            t.on_collision = h

    # --- timing ---------------------------------------------------------------------------------
    def time(self, repeats: int, chunk: int) -> tuple[float, float, float]:
        """us per call: reference, native from Python (each timed in chunks of
        `chunk` calls, each chunk's fastest of `repeats` passes, summed),
        native in numba (the whole batch in one loop, fastest of 3 x
        `repeats` passes: a pass takes a few ms)."""
        n = self.n
        starts = range(0, n, chunk)
        best = np.full((2, len(starts)), math.inf)
        nb = math.inf
        saved = self.patch_handlers(lambda rt, me, binders: None)
        try:
            for _ in range(repeats):
                for row, cases, run in ((0, self.ref_cases(), self.run_ref), (1, self.py_cases(), self.run_py)):
                    for j, s in enumerate(starts):
                        best[row, j] = min(best[row, j], _timed(run, cases[s:s + chunk]))
                    del cases
            loop = self.nb_loop()
            for _ in range(3 * repeats):
                batch = self.nb_batch(self.py_cases())
                nb = min(nb, _timed(lambda b, f=loop: f(*b), batch))
                del batch
        finally:
            self.restore_handlers(saved)
        ref, py = best.sum(axis=1)
        return ref / n * 1e6, py / n * 1e6, nb / n * 1e6


def object_slots(game) -> np.ndarray:
    nslots = max([len(t.defaults) for t in game.T] + [1])
    oslots = np.zeros((len(game.T), nslots), dtype=np.bool_)
    for t in game.T:
        for sl in t.object_slots:
            oslots[t.index, sl] = True
    return oslots


def bench_game(name: str, frames: int, repeats: int, min_calls: int, chunk: int) -> dict:
    game = load_game(name, engine="pybullet")      # the reference, whose parts are timed
    seed, played, calls = record(game, frames)
    solid = np.ascontiguousarray(np.asarray(game.world(seed).solid, dtype=bool))
    S = NF.statics(game, G.NativeWorld(solid, game.width, game.height, game.radii))
    oslots = object_slots(game)
    rows = {}
    for p in PARTS:
        if not calls[p]:
            continue
        part = Part(p, game, S, oslots, calls[p], min_calls)
        bad = part.check()
        if bad:
            raise SystemExit(f"{name}: {bad}")
        ref, py, nb = part.time(repeats, chunk)
        rows[p] = dict(calls=part.recorded, ref=ref, py=py, nb=nb)
    return dict(game=game.spec.name, frames=played, rows=rows, whole=whole_frame_us(game, played, repeats))


def whole_frame_us(game, frames: int, repeats: int) -> float:
    """The reference's whole frame (`Episode.step`, nothing wrapped) on the
    same episode, us a frame: each frame timed alone, its fastest of
    `repeats` episodes (they are deterministic), summed."""
    best = np.full(frames, math.inf)
    for _ in range(repeats):
        ep = game.episode(game.spec.seeds[0], game.spec.named_policy("reference"))
        gc.disable()
        try:
            for f in range(frames):
                t = time.perf_counter()
                ep.step()
                best[f] = min(best[f], time.perf_counter() - t)
        finally:
            gc.enable()
    return float(best.sum()) / frames * 1e6


def floors_us(repeats: int = 5, n: int = 2000) -> tuple[float, float, float]:
    """An empty kernel called from Python with act's 13 arguments; act in
    numba with nothing to do and for a free step (two objects far apart in
    an empty 9 x 9 arena, stepping forward and back)."""
    grid = NF.frozen_grid(G.NativeWorld(np.zeros((9, 9), dtype=np.bool_), 9.0, 9.0).grid)
    F = np.zeros((9, 128))
    F[NF.FHX] = 1.0
    F[NF.FX, 1] = 3.0
    I = np.full((4, 128), -1, dtype=np.int64)
    I[NF.ITPL, :2] = 0
    I[NF.ISTUN] = 0
    alive = np.zeros(128, dtype=np.bool_)
    alive[:2] = True
    ft = np.zeros((1, NF.NCOL))
    ft[0, NF.TR], ft[0, NF.TSTEP], ft[0, NF.TCOS], ft[0, NF.TLIM2] = 0.2, 0.04, 1.0, 0.5
    a = (F, I, alive, 2, ft, grid, False, 4.5, 4.5, 0, 1, 0.5, 0.5)
    _empty13(*a)
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(n):
            _empty13(*a)
        best = min(best, time.perf_counter() - t)
    out = [best / n * 1e6]
    reps = 50 * n
    scratch = NF.move_scratch(len(alive), grid[0])
    for bnf in (0, 1):
        _nb_act_floor(F, I, alive, 2, ft, grid, False, 4.5, 4.5, 0, bnf, 2, *scratch)
        best = math.inf
        for _ in range(repeats):
            t = time.perf_counter()
            _nb_act_floor(F, I, alive, 2, ft, grid, False, 4.5, 4.5, 0, bnf, reps, *scratch)
            best = min(best, time.perf_counter() - t)
        out.append(best / (2 * reps) * 1e6)
    return out[0], out[1], out[2]


def _median(xs) -> float:
    return float(np.median(xs)) if xs else math.nan


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", default="", help="comma-separated game names (default: all 14)")
    ap.add_argument("--frames", type=int, default=300, help="frames of each game's episode")
    ap.add_argument("--repeats", type=int, default=7, help="timed passes (the fastest is kept)")
    ap.add_argument("--min-calls", type=int, default=200,
                    help="a part with fewer recorded calls is timed on copies of them, cycled")
    ap.add_argument("--chunk", type=int, default=50,
                    help="reference and native-from-Python calls timed in chunks of this many (see above)")
    a = ap.parse_args(argv)
    t = time.perf_counter()
    NF.ensure_compiled()
    ready = time.perf_counter() - t
    d, idle, free = floors_us()
    print(f"native kernels ready in {ready:.2f} s; floors: dispatch (an empty kernel of act's 13 arguments, "
          f"from Python) {d:.2f} us; act in numba, one state's arrays: nothing to do {idle:.3f} us, "
          f"a free step {free:.3f} us")
    names = a.games.split(",") if a.games else game_names()
    print(f"us per call; ref = Sim method, py = native kernel called from Python (both: chunks of {a.chunk} "
          f"calls, each chunk's fastest of {a.repeats}), nb = native kernel in a numba loop (fastest of "
          f"{3 * a.repeats})")
    print(f"{'game':<16s} {'part':<9s} {'calls':>6s} {'ref':>9s} {'py':>8s} {'nb':>8s} "
          f"{'ref/py':>7s} {'ref/nb':>7s}")
    results = []
    for name in names:
        r = bench_game(name, a.frames, a.repeats, a.min_calls, a.chunk)
        results.append(r)
        first = True
        fr = [0.0, 0.0, 0.0]
        for p, row in r["rows"].items():
            per_frame = row["calls"] / r["frames"]
            fr = [fr[0] + per_frame * row["ref"], fr[1] + per_frame * row["py"], fr[2] + per_frame * row["nb"]]
            print(f"{(r['game'] if first else ''):<16s} {p:<9s} {row['calls']:6d} {row['ref']:9.2f} "
                  f"{row['py']:8.2f} {row['nb']:8.3f} {row['ref'] / row['py']:7.1f} {row['ref'] / row['nb']:7.1f}")
            first = False
        r["frame"] = fr
        r["share"] = fr[0] / r["whole"]
        print(f"{'':<16s} {'frame':<9s} {r['frames']:6d} {fr[0]:9.2f} {fr[1]:8.2f} {fr[2]:8.3f} "
              f"{fr[0] / fr[1]:7.1f} {fr[0] / fr[2]:7.1f}   whole frame {r['whole']:.1f} us, "
              f"parts {100 * r['share']:.0f}%", flush=True)
    print("median ratio over games (games with the part):")
    for p in PARTS:
        rows = [r["rows"][p] for r in results if p in r["rows"]]
        if rows:
            print(f"  {p:<9s} ({len(rows):2d}) ref/py {_median([x['ref'] / x['py'] for x in rows]):6.1f}  "
                  f"ref/nb {_median([x['ref'] / x['nb'] for x in rows]):6.1f}")
    fr_py = _median([r["frame"][0] / r["frame"][1] for r in results])
    fr_nb = _median([r["frame"][0] / r["frame"][2] for r in results])
    share = _median([r["share"] for r in results])
    print(f"median over {len(results)} games, the timed parts' sum per frame: ref/py {fr_py:.1f}, "
          f"ref/nb {fr_nb:.1f}; the parts' share of the reference's whole frame {100 * share:.0f}%")


if __name__ == "__main__":
    main()
