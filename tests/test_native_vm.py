"""The native interpreter (beyond_grid.native.vm) gives the Python engine's
values bit for bit.

States are recorded from reference episodes of every game; each program
(the game's named policies, every template's sensors and pure scripts,
candidates from the search's enumerator, random well-typed programs and
targeted cases: NaN paths, maxDirection ties, none objects, edge-of-arena
rundist) is compiled twice, by `dsl.compile_expr` (run by a `Sim` bound to
the state) and by `dsl.bytecode` (run by the VM on the native view of the
same state), and the two values are compared by their bits (NaN equals NaN,
whatever its payload: the Python engine makes NaN both ways).
"""
from __future__ import annotations

import functools
import math
import struct

import numpy as np
import pytest

import dsl
from beyond_grid import movement as mv
from beyond_grid.engine import Sim
from beyond_grid.engines import load_game
from beyond_grid.native import vm
from beyond_grid.native.state import M_SOLID, native_state, template_table
from beyond_grid.registry import game_names
from dsl.bytecode import compile_bytecode, disassemble
from dsl.errors import DslError
from dsl.forms import impure
from dsl.typecheck import analyse
from dsl.types import Type
from synth.counts import sample_candidates
from tests.programs import ProgramGen

GAMES = tuple(game_names())

# Targeted programs (in the player's env; names missing in a game are skipped):
TARGETED = (
    "(alignment (- (dir self) (dir self)) (dir self))",          # zero vector: NaN
    "(alignment (dir self) (left (dir self)))",
    "(maxDirection (alignment #0 (- (dir self) (dir self))))",   # NaN everywhere: zero
    "(maxDirection (alignment #0 #0))",                          # a tie everywhere: the heading
    "(maxDirection (raydist #0))",
    "(maxDirection (* (raydist #0) (gap #0)))",
    "(maxDirection (raydist (maxDirection (alignment #1 #0))))",  # nested
    "(maxDirection (x2 (raydist (left (- (dir self) #0)))))",
    "(raydist (- (dir self) (dir self)))",                       # zero: -1
    "(gap (- (dir self) (dir self)))",
    "(gap (dir self))",
    "(distance self none)",
    "(distance none none)",
    "(to none)", "(from none)", "(dir none)", "(goto none)", "(goto self)",
    "(to self)", "(from self)",
    "(equipped none)", "(holder none)", "(getTemplate none)", "(getTemplate self)",
    "(sees none self)", "(sees self none)", "(near self none)",
    "(beamcast (- (dir self) (dir self)))", "(beamcast (dir self))", "(beamcast (left (dir self)))",
    "(< (dotproduct (dir self) (left (dir self))) 0.5)",
    "(go (- (dir self) (dir self)))", "(turn (left (dir self)))", "use",
    "(if (< 1e300 (square 1e300)) (go (dir self)) (turn (right (dir self))))",
    "(- (* 3.5 (x2 -0.0)) (- 1.0))",
)


def _targeted_for(spec) -> list[str]:
    out = list(TARGETED)
    for t in spec.templates:
        out += [f"(rundist (dir self) {t.name})", f"(rundist (left (dir self)) {t.name})",
                f"(maxDirection (rundist #0 {t.name}))",
                f"(closest self {t.name} all)", f"(closest self {t.name} allVisible)",
                f"(closest none {t.name} all)", f"(amount {t.name})",
                f"(closest self ({t.name} #0) allVisible)",
                f"(closest self (and ({t.name} #0) (< (distance #0 self) 3.0)) all)",
                f"(closest (closest self {t.name} all) (not (== #0 self)) all)"]
    if spec.tiles:
        out += ["(tile (dir self))", "(tile (* 100.0 (dir self)))", "(tile (- (dir self) (dir self)))",
                "(tile (* 1e308 (x2 (dir self))))"]
    return out


def _bits(x) -> int:
    x = float(x)
    if x != x:
        return -1                     # any NaN
    return struct.unpack("<q", struct.pack("<d", x))[0]


def canon(t: Type, v):
    """A value in a comparable form: floats by their bits."""
    if t is Type.BOOL:
        return bool(v)
    if t in (Type.OBJECT, Type.TEMPLATE, Type.LIST):
        return int(v)
    if t is Type.FLOAT:
        return _bits(v)
    if t is Type.VECTOR:
        return (_bits(v[0]), _bits(v[1]))
    if t is Type.ACTION:
        return (int(v[0]), bool(v[1]), _bits(v[2]), _bits(v[3]))
    return v


# --- recorded states -------------------------------------------------------------------------------

@functools.cache
def recorded(name: str, states: int, stride: int, seeds: int = 1):
    """(game, [State]) from the game's reference-policy episodes: a state
    every `stride` frames, the initial one included."""
    game = load_game(name, engine="pybullet")      # the reference records the states
    out = []
    for seed in game.spec.seeds[:seeds]:
        ep = game.episode(seed, game.spec.named_policy("reference"))
        out.append(ep.state.copy())
        while len(out) < states * (1 + game.spec.seeds.index(seed)) and not ep.done:
            for _ in range(stride):
                if ep.done:
                    break
                ep.step()
            out.append(ep.state.copy())
    return game, out


def _edge_states(game, states):
    """Targeted states: the player at an arena corner (outside the inscribed
    circle: rundist's NaN path) and at the centre heading exactly +x (a
    mirror-symmetric open arena: maxDirection's ties)."""
    out = []
    p = game.player_index
    base = states[0]
    for (x, y, hx, hy) in ((0.5 * game.width - 0.35, 0.5 * game.height - 0.35, 1.0, 0.0),
                           (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, -1.0)):
        s = base.copy()
        for o in s.objects():
            if s.tpl[o] == p:
                s.x[o], s.y[o], s.hx[o], s.hy[o] = x, y, hx, hy
                break
        out.append(s)
    return out


# --- programs --------------------------------------------------------------------------------------

def programs(game, n_candidates: int, n_random: int):
    """(label, template index, node, env, expected type) to compare."""
    spec = game.spec
    player = spec.player_template
    penv = player.env(effects=False)
    out = []
    for name in spec.policy_names():
        node = dsl.parse(spec.named_policy(name))
        try:
            dsl.check(node, penv, Type.ACTION)
        except DslError:      # Hide's original:3 names the original's undefined `f075`
            continue
        out.append((f"policy {name}", player.index, node, penv, Type.ACTION))
    for t in spec.templates:
        env = t.env()
        for s in t.sensors:
            out.append((f"{t.name}.sensor {s.name}", t.index, s.expr, env, s.type))
        if t.script is not None and t.index != player.index:
            out.append((f"{t.name}.script", t.index, t.script, env, Type.ACTION))
    for k, node in enumerate(sample_candidates(spec, n_candidates)):
        out.append((f"candidate {k}", player.index, node, penv, Type.ACTION))
    for text in _targeted_for(spec):
        try:
            node = dsl.parse(text)
            dsl.check(node, penv)
        except DslError:
            continue
        out.append(("targeted", player.index, node, penv, None))
    gen = ProgramGen(7, penv, max_depth=4)
    made = 0
    for k in range(20 * n_random):
        if made >= n_random:
            break
        t = (Type.ACTION, Type.FLOAT, Type.VECTOR, Type.OBJECT, Type.BOOL)[k % 5]
        node = gen.gen(t, 0, ())
        try:                  # the generator's names are its own env's: keep what checks here
            dsl.check(node, penv)
        except DslError:
            continue
        out.append((f"random {k}", player.index, node, penv, None))
        made += 1
    return out


def compare(game, states, progs):
    """(pairs compared, skipped programs, mismatches): every program on every
    state, for every existing object of its template."""
    compiled = []
    skipped = []
    for label, tpl, node, env, expected in progs:
        _, res = analyse(node, env, expected)
        if impure(node, res, env.binders):      # effects and draws: tests/test_native_effects.py
            skipped.append((label, "impure"))
            continue
        bc = compile_bytecode(node, env, expected=expected)
        fn = dsl.compile_expr(node, env, expected=expected)
        compiled.append((label, tpl, bc, fn))
    pairs = 0
    bad = []
    tt = template_table(game)
    for k, state in enumerate(states):
        w = native_state(game, state, tt)
        sim = Sim(game, state)
        objs = state.objects()
        for label, tpl, bc, fn in compiled:
            for me in objs:
                if state.tpl[me] != tpl:
                    continue
                with np.errstate(all="ignore"):
                    want = fn(sim, me, ())
                got = vm.evaluate(bc, w, me)
                pairs += 1
                if canon(bc.type, want) != canon(bc.type, got):
                    bad.append((label, bc.text, k, me, want, got))
    return pairs, skipped, bad


def _report(bad) -> str:
    return "\n".join(f"{label} state {k} obj {me}: {text}\n  python {want!r}\n  native {got!r}"
                     for label, text, k, me, want, got in bad[:8])


@pytest.mark.parametrize("name", GAMES)
def test_vm_matches_python_engine(name):
    game, states = recorded(name, 4, 45)
    states = states + _edge_states(game, states)
    pairs, skipped, bad = compare(game, states, programs(game, 50, 40))
    assert not bad, f"{len(bad)} of {pairs} differ:\n{_report(bad)}"
    assert pairs >= 50 * len(states)


@pytest.mark.slow
@pytest.mark.parametrize("name", GAMES)
def test_vm_matches_python_engine_exhaustive(name):
    game, states = recorded(name, 12, 97, seeds=3)
    states = states + _edge_states(game, states)
    pairs, skipped, bad = compare(game, states, programs(game, 400, 400))
    assert not bad, f"{len(bad)} of {pairs} differ:\n{_report(bad)}"



def test_native_state_views_the_state_and_types_alike():
    """F, I, alive and surf are the State's own buffers; a level with solid
    tiles gives the same numba type as one without (one compile of run);
    action-typed storage is refused, not misread."""
    from types import SimpleNamespace as NS

    import numba
    seen = set()
    for name in ("ButtonCats", "Hide"):
        game, states = recorded(name, 1, 1)
        s = states[0]
        w = native_state(game, s)
        assert w.F is s._f and w.I is s._i and w.alive is s.alive
        assert np.shares_memory(w.surf, s.surface)
        assert (w.meta[M_SOLID] != 0.0) == (name == "Hide")
        seen.add(numba.typeof(w))
    assert len(seen) == 1, seen
    sensor = NS(slot=0, type=Type.ACTION)
    spec = NS(templates=[NS(name="A", sensors=[sensor], lets=[])])
    with pytest.raises(ValueError, match="action-typed"):
        native_state(NS(spec=spec), NS(capacity=1))


# --- the bytecode compiler ---------------------------------------------------------------------------

def test_a_bytecode_error_is_one_line_naming_its_place():
    env = dsl.Env(names={"t": (0, Type.FLOAT)}, templates=("A",), effects=True, tiles=True)
    with pytest.raises(DslError) as e:
        compile_bytecode(dsl.parse("(seq (reward 1.0)\n  (= t (dir self)))"), env)
    line = e.value.one_line()
    assert "\n" not in line and line.startswith("program:2:")


def test_if_is_lazy_and_and_evaluates_both_sides():
    env = dsl.Env(names={}, templates=("A",))
    prog = compile_bytecode(dsl.parse("(if (and true false) (go (dir self)) (turn (dir self)))"), env)
    ops = [line.split()[1] for line in disassemble(prog)]
    assert ops.count("JMPF") == 1 and "AND" in ops and ops.index("AND") < ops.index("JMPF")
    assert prog.type is Type.ACTION and prog.width == 4


# --- the wall-end band ---------------------------------------------------------------------------

TILE_GAMES = ("Hide", "Seek", "Lawnmower", "Vacuum", "Pathfinding")
BAND_OFFSETS = (0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7, -1e-7, 1e-5, -1e-5, 1e-4, -1e-4, 2e-4, -2e-4,
                3.5e-4, -3.5e-4, 5e-4, -5e-4)


def band_states(game, base, n: int, seed: int):
    """Copies of `base` with the player placed so that its heading's ray
    passes within 5e-4 of a wall end of the union for its radius (the band
    where pybullet's answer and the exact rule's may differ, see
    beyond_grid.world): two of three aimed past a union vertex from a random
    open point, one running along a wall's line, a hair to either side,
    toward its end (as tests/test_native_geometry.py's band rays). Also the
    number of them whose first cast pybullet answers with a vertex's marker
    (the reference then takes the exact rule's fraction)."""
    from beyond_grid.world import pybullet
    rs = np.random.default_rng(seed)
    w = base.world
    p = next(o for o in base.objects() if base.tpl[o] == game.player_index)
    r = game.T[game.player_index].r
    geo = w._ensure_body(r)
    hw, hh = 0.5 * game.width - r, 0.5 * game.height - r
    out = []
    rays = []
    while len(out) < n:
        off = BAND_OFFSETS[rs.integers(len(BAND_OFFSETS))]
        if len(out) % 3 < 2:
            v = rs.integers(len(geo.vx))
            x, y = float(rs.uniform(-hw, hw)), float(rs.uniform(-hh, hh))
            L = math.hypot(geo.vx[v] - x, geo.vy[v] - y)
            if L < 0.3:
                continue
            a = math.atan2(geo.vy[v] - y, geo.vx[v] - x) + off / L
            ux, uy = math.cos(a), math.sin(a)
        else:
            kind, c, lo, hi = geo.table[rs.integers(len(geo.table))][:4]
            end = lo if rs.random() < 0.5 else hi
            back = float(rs.uniform(0.2, 3.0)) * (1.0 if end == lo else -1.0)
            if kind == 0.0:                 # along x = c toward its end at y = end
                x, y, ux, uy = c + off, end - back, 0.0, math.copysign(1.0, back)
            else:
                x, y, ux, uy = end - back, c + off, math.copysign(1.0, back), 0.0
        if not (-hw <= x <= hw and -hh <= y <= hh) or w.inside(x, y, r):
            continue
        s = base.copy()
        s.x[p], s.y[p], s.hx[p], s.hy[p] = x, y, ux, uy
        out.append(s)
        lim = mv.bound_hit(x, y, ux, uy, r, 0.5 * game.width, 0.5 * game.height)
        rays.append((x, y, x + ux * lim, y + uy * lim))
    q = np.array(rays)
    z = np.full(len(q), geo.z)
    hits = pybullet().rayTestBatch(np.stack([q[:, 0], q[:, 1], z], 1), np.stack([q[:, 2], q[:, 3], z], 1),
                                   physicsClientId=w._client)
    return out, sum(h[0] == geo.marker for h in hits)


BAND_PROGRAMS = ("(raydist (dir self))", "(maxDirection (raydist #0))", "(maxDirection (* (raydist #0) (gap #0)))",
                 "(if (< (raydist (dir self)) 1.0) (turn (left (dir self))) (go (dir self)))")


@pytest.mark.parametrize("name", TILE_GAMES)
def test_vm_rays_in_the_wall_end_band(name):
    game, states = recorded(name, 1, 1)
    penv = game.spec.player_template.env(effects=False)
    texts = list(BAND_PROGRAMS) + [f"(rundist (dir self) {t.name})" for t in game.spec.templates]
    progs = [("band", game.player_index, dsl.parse(t), penv, None) for t in texts]
    band, marked = band_states(game, states[0], 60, 11)
    pairs, skipped, bad = compare(game, band, progs)
    assert not skipped
    assert not bad, f"{len(bad)} of {pairs} differ:\n{_report(bad)}"
    assert marked >= 10, marked          # the band is reached, not just approached


@pytest.mark.slow
@pytest.mark.parametrize("name", TILE_GAMES)
def test_vm_rays_in_the_wall_end_band_exhaustive(name):
    game, states = recorded(name, 6, 60, seeds=3)
    penv = game.spec.player_template.env(effects=False)
    texts = list(BAND_PROGRAMS) + [f"(rundist (dir self) {t.name})" for t in game.spec.templates]
    progs = [("band", game.player_index, dsl.parse(t), penv, None) for t in texts]
    marked = 0
    for k, base in enumerate(states):
        band, m = band_states(game, base, 300, 100 + k)
        n, skipped, bad = compare(game, band, progs)
        assert not skipped
        assert not bad, f"base {k}: {len(bad)} of {n} differ:\n{_report(bad)}"
        marked += m
    assert marked >= 100 * len(states), marked
