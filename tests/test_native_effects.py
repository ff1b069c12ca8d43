"""Every DSL program of every game, effects and random draws included, run
by the native interpreter (beyond_grid.native.vm over the game's linked
programs, beyond_grid.native.programs) leaves the state the Python engine
leaves, bit for bit.

States are recorded from reference episodes. On each, every program a
template has (its onFrame, its sensors block, its script, onUse,
onCollision with #0 each other live object) runs for each live object of
the template, and the game's onFrame once, twice over copies of the state:
by the compiled Python function on a `Sim`, and natively on the native
view; `create T` runs for every template (its lets, called by CREATE).
Compared: every float field by its bits, the integer fields, alive, n,
contact, the surface, the storage (encoded), the score's bits, the
generator, the queued destroys, and a script's action. Counters show the
effects ran (draws, creates, destroys, storage writes, score changes)."""
from __future__ import annotations

import functools

import numpy as np
import pytest

import dsl
from beyond_grid.engine import Sim
from beyond_grid.engines import load_game
from beyond_grid.native import programs as NP
from beyond_grid.native import vm
from beyond_grid.native.state import encode_storage, native_state, store
from beyond_grid.registry import game_names
from dsl.env import Env
from dsl.types import Type

GAMES = tuple(game_names())
KINDS = (NP.P_FRAME, NP.P_SENSORS, NP.P_SCRIPT, NP.P_USE, NP.P_COLLISION)


def _bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def differences(game, a, b) -> list[str]:
    """What differs between two states (empty: equal, floats as bits)."""
    out = []
    if a.n != b.n:
        out.append(f"n {a.n} != {b.n}")
    n = max(a.n, b.n)
    if not np.array_equal(_bits(a._f[:, :n]), _bits(b._f[:, :n])):
        r, o = np.argwhere(_bits(a._f[:, :n]) != _bits(b._f[:, :n]))[0]
        out.append(f"F[{r}, {o}] {a._f[r, o]!r} != {b._f[r, o]!r}")
    if not np.array_equal(a._i[:, :n], b._i[:, :n]):
        out.append(f"I {a._i[:, :n].tolist()} != {b._i[:, :n].tolist()}")
    if not np.array_equal(a.alive, b.alive):
        out.append("alive")
    if not np.array_equal(a.contact, b.contact):
        out.append("contact")
    if not np.array_equal(a.surface, b.surface):
        out.append("surface")
    if not np.array_equal(_bits(encode_storage(game, a)), _bits(encode_storage(game, b))):
        out.append(f"storage {a.storage[:n]} != {b.storage[:n]}")
    if _bits([a.score]) != _bits([b.score]):
        out.append(f"score {a.score!r} != {b.score!r}")
    if (a.rng.state, a.rng.inc) != (b.rng.state, b.rng.inc):
        out.append("generator")
    # the objects queued for destroying, in the order first queued (the native queue keeps each
    # once; the reference queues repeats and skips them when the frame ends)
    if list(dict.fromkeys(a.pending)) != list(dict.fromkeys(b.pending)):
        out.append(f"pending {a.pending} != {b.pending}")
    return out


def run_native(game, gp, s, pc, me, binders) -> vm.Scratch:
    """Run the linked program at `pc` natively on `s` (changed in place, as
    the reference's Sim changes its state); the scratch holding its value."""
    w = native_state(game, s, lets=gp.lets)
    sc = vm.scratch_for(gp.stack, s.capacity)
    sc.run(gp.code, gp.consts, w, pc, me, binders)
    store(game, s, w)
    return sc


@functools.cache
def recorded(name: str, states: int, stride: int):
    game = load_game(name, engine="pybullet")      # the reference records the states
    ep = game.episode(game.spec.seeds[0], game.spec.named_policy("reference"))
    out = [ep.state.copy()]
    while len(out) < states and not ep.done:
        for _ in range(stride):
            if not ep.done:
                ep.step()
        out.append(ep.state.copy())
    return game, tuple(out)


def _python(game, info, kind, sim, me, binders):
    if kind == NP.P_FRAME:
        return info.on_frame(sim, me, ())
    if kind == NP.P_SENSORS:
        store_ = sim.storage[me]
        for slot, fn in info.sensors:
            store_[slot] = fn(sim, me, ())
        return None
    if kind == NP.P_SCRIPT:
        return info.script(sim, me, ())
    if kind == NP.P_USE:
        return info.on_use(sim, me, ())
    return info.on_collision(sim, me, binders)


def check(name: str, states: int, stride: int, others: int):
    game, recs = recorded(name, states, stride)
    creates = [(dsl.parse(f"(create {t.name})"),
                Env(names={}, templates=game.spec.template_names, effects=True, tiles=game.spec.tiles))
               for t in game.spec.templates]
    gp = NP.link_programs(game, extra=creates)
    counts = dict.fromkeys(("runs", "draws", "creates", "destroys", "stores", "scores"), 0)
    bad = []

    def one(label, s, pc, me, binders, py):
        a, b = s.copy(), s.copy()
        sim = Sim(game, a)
        with np.errstate(all="ignore"):
            want = py(sim, me, binders)
        sim.flush()
        sc = run_native(game, gp, b, pc, me, binders)
        diff = differences(game, a, b)
        if label.endswith("script") and not diff:
            got = vm.decode(Type.ACTION, sc.st)
            if _bits(want[2:]).tolist() != _bits(got[2:]).tolist() or tuple(want[:2]) != tuple(got[:2]):
                diff.append(f"action {want} != {got}")
        if diff:
            bad.append(f"{name} {label} me {me} binders {binders}: " + "; ".join(diff))
        counts["runs"] += 1
        counts["draws"] += (a.rng.state != s.rng.state)
        counts["creates"] += (a.n > s.n or sum(a.alive) > sum(s.alive))
        counts["destroys"] += len(a.pending) > len(s.pending)
        counts["stores"] += a.storage != s.storage
        counts["scores"] += a.score != s.score

    for k, s in enumerate(recs):
        if game.on_frame is not None:
            one(f"state {k} game onFrame", s, gp.game_frame, -1, (),
                lambda sim, me, bs: game.on_frame(sim, me, ()))
        objs = s.objects()
        for info in game.T:
            mine = [o for o in objs if s.tpl[o] == info.index]
            for kind in KINDS:
                pc = int(gp.entry[info.index, kind])
                if pc < 0:
                    continue
                for me in mine:
                    if kind == NP.P_COLLISION:
                        for other in [o for o in objs if o != me][:others]:
                            one(f"state {k} {info.name} onCollision", s, pc, me, (other,),
                                functools.partial(_python, game, info, kind))
                    else:
                        one(f"state {k} {info.name} {('onFrame', 'sensors', 'script', 'onUse')[kind]}",
                            s, pc, me, (), functools.partial(_python, game, info, kind))
        for t, pc in enumerate(gp.extra):
            one(f"state {k} create {game.T[t].name}", s, pc, -1, (),
                lambda sim, me, bs, t=t: sim.create(t))
    return counts, bad


@pytest.mark.parametrize("name", GAMES)
def test_every_program_leaves_the_python_engines_state(name):
    counts, bad = check(name, 10, 37, 4)
    assert not bad, f"{len(bad)} of {counts['runs']} differ:\n" + "\n".join(bad[:6])
    assert counts["runs"] >= 25 and counts["creates"] > 0, counts


def test_the_effects_are_reached():
    """Over all games: programs that drew, created, queued destroys, wrote
    storage and changed the score were compared, not only ones that did nothing."""
    total = dict.fromkeys(("runs", "draws", "creates", "destroys", "stores", "scores"), 0)
    for name in GAMES:
        counts, _ = check(name, 10, 37, 4)
        for k, v in counts.items():
            total[k] += v
    assert all(v > 20 for v in total.values()), total


@pytest.mark.slow
@pytest.mark.parametrize("name", GAMES)
def test_every_program_leaves_the_python_engines_state_exhaustive(name):
    counts, bad = check(name, 30, 31, 1000)
    assert not bad, f"{len(bad)} of {counts['runs']} differ:\n" + "\n".join(bad[:6])


def test_the_native_constants_are_the_engines():
    """The numbers the kernels freeze at compile time, copied from the
    reference engine's module (numba reads module constants, not imports
    of the engine, which would pull pybullet into the kernels' modules)."""
    from beyond_grid import engine as E
    from beyond_grid.native import frame as NF
    assert (vm.THROW_SPEED, vm.THROW_STUN, vm.HEARING, vm.VISION_COS) == \
        (E.THROW_SPEED, E.THROW_STUN, E.HEARING, E.VISION_COS)
    assert (NF.GRAVITY, NF.HOLD_DROP) == (E.GRAVITY, E.HOLD_DROP)


def test_closest_whose_predicate_creates_scans_the_objects_it_started_with():
    """The reference's `closest` scans a snapshot of the objects (its
    predicate may create more, in a low free slot or above the last): the
    native loop scans the same snapshot."""
    game, recs = recorded("ButtonCheese", 10, 37)
    mouse = game.spec.player_template
    env = mouse.env()          # effects allowed, as in a handler
    texts = ["(closest self (seq (create Cheese) (== (getTemplate #0) Cheese)) all)",
             "(closest self (seq (create Cheese) (create Cheese) (not (== #0 none))) allVisible)",
             "(closest self (== (getTemplate #0) Cheese) all)"]
    nodes = [dsl.parse(t) for t in texts]
    gp = NP.link_programs(game, extra=[(node, env) for node in nodes])
    grew = 0
    for s in recs:
        me = next(o for o in s.objects() if s.tpl[o] == mouse.index)
        for node, pc in zip(nodes, gp.extra):
            a, b = s.copy(), s.copy()
            sim = Sim(game, a)
            want = dsl.compile_expr(node, env)(sim, me, ())
            sim.flush()
            sc = run_native(game, gp, b, pc, me, ())
            assert differences(game, a, b) == [] and int(sc.st[0]) == want, (dsl.to_text(node), want, sc.st[0])
            grew += a.n > s.n
    assert grew > 0
