"""The native bytecode interpreter (beyond_grid.native.vm) against the
Python-compiled function (dsl.compiler), measured in the same run.

    python benchmarks/vm.py [--games MouseCats,Hide] [--states 8] [--candidates 40] [--repeats 3]

Per game, on states recorded every 45 frames of its reference policy's
first seed: its named policies and `--candidates` enumerated candidates,
each evaluated for every player object of every state, three ways:

* python: `fn(sim, me, ())` on a `Sim` bound to the state, its ray cache
  cleared before every call (it would answer a repeated call for free);
* vm call: `vm.run(...)` from Python (numba's dispatch and argument
  unboxing included: what a Python caller pays);
* vm inner: `vm.run_repeat` (the interpreter alone, 50 calls inside numba).

Values are checked equal first (the tests do it by bits). Then the
per-candidate compile cost: `dsl.parse` + `dsl.compile_expr` (check,
Python codegen, `compile`, `exec`; its cache cleared) against `dsl.parse`
+ `dsl.bytecode.compile_bytecode` (check, emit), over the candidates' text.
Printed: us per evaluation (mean over programs and states, fastest of
`--repeats`) and the ratios python / vm.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dsl  # noqa: E402
from beyond_grid.engine import Sim  # noqa: E402
from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.native import vm  # noqa: E402
from beyond_grid.native.state import native_state, template_table  # noqa: E402
from beyond_grid.registry import game_names  # noqa: E402
from dsl import compiler  # noqa: E402
from dsl.bytecode import compile_bytecode  # noqa: E402
from dsl.types import Type  # noqa: E402
from synth.counts import sample_candidates  # noqa: E402

INNER = 50


def record(game, n: int, stride: int = 45):
    ep = game.episode(game.spec.seeds[0], game.spec.named_policy("reference"))
    out = [ep.state.copy()]
    while len(out) < n and not ep.done:
        for _ in range(stride):
            if ep.done:
                break
            ep.step()
        out.append(ep.state.copy())
    return out


def _best(f, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def bench_game(name: str, n_states: int, n_cand: int, repeats: int) -> dict:
    game = load_game(name, engine="pybullet")
    spec = game.spec
    env = spec.player_template.env(effects=False)
    texts = []
    for p in spec.policy_names():
        t = spec.named_policy(p)
        try:
            dsl.check(dsl.parse(t), env, Type.ACTION)
        except dsl.DslError:
            continue
        texts.append(t)
    texts += [dsl.to_text(c) for c in sample_candidates(spec, n_cand)]
    states = record(game, n_states)
    tt = template_table(game)
    cases = []          # (fn, prog, sim, world, me)
    for s in states:
        w = native_state(game, s, tt)
        sim = Sim(game, s)
        for me in s.objects():
            if s.tpl[me] != game.player_index:
                continue
            for t in texts:
                node = dsl.parse(t)
                cases.append((dsl.compile_expr(node, env, expected=Type.ACTION),
                              compile_bytecode(node, env, expected=Type.ACTION), sim, w, me))
    sc = vm.Scratch(max(p.stack for _f, p, _s, _w, _m in cases), states[0].capacity)
    st, bd, lf, lk, fe, cs = sc.st, sc.bd, sc.lf, sc.lk, sc.fe, sc.cs
    with np.errstate(all="ignore"):
        for fn, prog, sim, w, me in cases:          # equal values first (and numba warmed up)
            want = fn(sim, me, ())
            got = vm.evaluate(prog, w, me)
            if want != got and not all(a != a and b != b for a, b in zip(want, got) if a != b):
                raise SystemExit(f"{name}: {prog.text}: python {want} native {got}")
            vm.run_repeat(prog.code, prog.consts, w, me, st, bd, lf, lk, fe, cs, 1)

        def py():
            for fn, _p, sim, _w, me in cases:
                sim._cache.clear()
                fn(sim, me, ())

        def call():
            run = vm.run
            for _f, p, _s, w, me in cases:
                run(p.code, p.consts, w, 0, me, st, bd, lf, lk, fe, cs)

        def inner():
            rep = vm.run_repeat
            for _f, p, _s, w, me in cases:
                rep(p.code, p.consts, w, me, st, bd, lf, lk, fe, cs, INNER)

        n = len(cases)
        t_py = _best(py, repeats) / n
        t_call = _best(call, repeats) / n
        t_inner = _best(inner, repeats) / (n * INNER)

    # compile cost per candidate, from text
    def comp_py():
        for t in texts:
            compiler._CACHE.clear()
            dsl.compile_expr(dsl.parse(t), env, expected=Type.ACTION)

    def comp_bc():
        for t in texts:
            compile_bytecode(dsl.parse(t), env, expected=Type.ACTION)

    c_py = _best(comp_py, repeats) / len(texts)
    c_bc = _best(comp_bc, repeats) / len(texts)
    return dict(game=name, programs=len(texts), evals=n, py=t_py, call=t_call, inner=t_inner,
                c_py=c_py, c_bc=c_bc)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--games", default=",".join(game_names()))
    ap.add_argument("--states", type=int, default=8)
    ap.add_argument("--candidates", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    us = 1e6
    print(f"{'game':16s} {'evals':>6s} {'python':>8s} {'vm call':>8s} {'vm inner':>8s} "
          f"{'py/call':>8s} {'py/inner':>8s} | {'compile py':>10s} {'bytecode':>9s} {'ratio':>6s}")
    rows = []
    for name in a.games.split(","):
        r = bench_game(name, a.states, a.candidates, a.repeats)
        rows.append(r)
        print(f"{name:16s} {r['evals']:6d} {r['py'] * us:8.2f} {r['call'] * us:8.2f} {r['inner'] * us:8.3f} "
              f"{r['py'] / r['call']:8.1f} {r['py'] / r['inner']:8.1f} | {r['c_py'] * us:10.1f} "
              f"{r['c_bc'] * us:9.1f} {r['c_py'] / r['c_bc']:6.1f}", flush=True)
    if len(rows) > 1:
        g = np.exp
        geo = {k: float(g(np.mean([np.log(r['py'] / r[k]) for r in rows]))) for k in ("call", "inner")}
        cg = float(g(np.mean([np.log(r['c_py'] / r['c_bc']) for r in rows])))
        print(f"geometric mean ratios: python/vm call {geo['call']:.1f}, python/vm inner "
              f"{geo['inner']:.1f}, compile python/bytecode {cg:.1f}")


if __name__ == "__main__":
    main()
