"""The RL interfaces (beyond_grid.envs, docs/rl.md): Gymnasium envs for the 14
games, the SB3 VecEnvs, the PettingZoo env, the PPO entry point.

Gymnasium and PettingZoo checks run wherever the dev extra is installed; the
Stable-Baselines3 / torch parts skip where torch is not importable."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import beyond_grid.envs as E  # noqa: E402 - only after the gymnasium importorskip above
from beyond_grid.envs.core import N_ACTIONS, ORDER, USE, BeyondGridEnv, Observer  # noqa: E402 - as above

GAMES = E.game_list()
SHORT = 40          # frames per episode in the checkers


def _sb3():
    pytest.importorskip("torch")
    return pytest.importorskip("stable_baselines3")


# --- registration and the checkers ----------------------------------------------------------

def test_every_game_registered():
    assert len(GAMES) == 14
    for g in GAMES:
        assert E.env_id(g) in gym.registry
    env = gym.make("beyond_grid/MouseCats-v0", frames=SHORT)
    assert isinstance(env.unwrapped, BeyondGridEnv)
    env.close()
    # the module-qualified id works without importing the package first
    env = gym.make("beyond_grid.envs:beyond_grid/Chase-v0", frames=SHORT)
    env.close()


@pytest.mark.parametrize("game", GAMES)
def test_gymnasium_check_env(game):
    from gymnasium.utils.env_checker import check_env
    env = gym.make(E.env_id(game), frames=SHORT, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no checker warning either
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


@pytest.mark.parametrize("game", GAMES)
def test_sb3_check_env(game):
    _sb3()
    from stable_baselines3.common.env_checker import check_env
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(BeyondGridEnv(game, frames=SHORT), warn=True)


# --- observation and action semantics -------------------------------------------------------

def test_direction_order_is_max_directions():
    assert ORDER[:5] == [0, 1, -1, 2, -2]
    assert ORDER[-1] == 16 and len(ORDER) == 32 and sorted(ORDER) == list(range(-15, 17))


def test_rays_are_raydist_in_the_32_directions():
    # the reference engine's Sim, read directly (test_envs_native: the native env's are the same)
    env = BeyondGridEnv("Pathfinding", frames=200, engine="pybullet")
    obs, _ = env.reset(seed=4)
    for _ in range(30):
        obs, *_ = env.step(5)
    sim, me = env.ep.sim, env._me
    hx, hy = sim.heading(me)
    diag = math.hypot(env.game.width, env.game.height)
    for j, k in enumerate(ORDER):
        a = math.atan2(hy, hx) + k * math.pi / 32
        d = sim.sweep(me, math.cos(a), math.sin(a))
        assert obs[j] == pytest.approx(min(max(d, 0.0), diag) / diag, abs=1e-5)


def test_object_sensor_features_in_the_agent_frame():
    env = BeyondGridEnv("MouseCats", frames=200, engine="pybullet")      # (as above)
    obs, _ = env.reset(seed=3)
    sim, me = env.ep.sim, env._me
    k = env.obs.labels.index("cat.exists")
    cat = env.game.T[env.game.player_index].sensors[0][1](sim, me, ())
    (px, py), (qx, qy), (hx, hy) = sim.pos(me), sim.pos(cat), sim.heading(me)
    dx, dy = qx - px, qy - py
    r = math.hypot(dx, dy)
    assert obs[k] == 1.0
    assert obs[k + 1] == pytest.approx(r / math.hypot(9, 9), abs=1e-6)
    assert obs[k + 2] == pytest.approx((dx * hx + dy * hy) / r, abs=1e-6)
    assert obs[k + 3] == pytest.approx((dy * hx - dx * hy) / r, abs=1e-6)


def test_tile_probes_only_where_the_game_has_tiles():
    assert BeyondGridEnv("Lawnmower").observation_space.shape == (64,)
    assert "tile+0" in BeyondGridEnv("Seek").obs.labels
    assert not any(x.startswith("tile") for x in BeyondGridEnv("MouseCats").obs.labels)


@pytest.mark.parametrize("game", ["MouseCats", "Lawnmower", "Dodgeball"])
def test_action_zero_is_the_trivial_policy(game):
    """Action 0 (go along direction 0) is `(go (dir self))`: the same score
    and the same state, storage included (observing changes nothing)."""
    env = BeyondGridEnv(game, frames=300)
    env.reset(seed=3)
    total, done = 0.0, False
    while not done:
        _, r, te, tr, _ = env.step(0)
        total += r
        done = te or tr
    ref = env.game.episode(3, "(go (dir self))", frames=300)
    assert total == ref.run()
    assert env.ep.state.same_as(ref.state)


def test_football_controls_the_first_player_only():
    """The agent steers the first PlayerB; the other four run the file policy."""
    env = BeyondGridEnv("Football", frames=300)
    env.reset(seed=3)
    for _ in range(300):
        env.step(0)
    g = env.game
    script = g.T[g.player_index].script
    first = g.initial_state(3)
    first_b = next(o for o in first.objects() if first.tpl[o] == g.player_index)

    def policy(rt, me, b=()):
        if me == first_b:
            return (1, False) + rt.heading(me)
        return script(rt, me, b)
    ref = g.episode(3, policy, frames=300)
    ref.run()
    assert env.ep.state.same_as(ref.state)


def test_use_is_masked_without_on_use():
    for game, has in (("Dodgeball", True), ("Football", True), ("ProtectTheChild", True),
                      ("MouseCats", False), ("Vacuum", False)):
        m = BeyondGridEnv(game).action_masks()
        assert m.shape == (N_ACTIONS,) and m.dtype == bool
        assert m[:USE].all() and bool(m[USE]) is has
    assert Observer.action(USE, 1.0, 0.0) == (0, True, 0.0, 0.0)
    assert Observer.action(32, 1.0, 0.0) == (0, False, 1.0, 0.0)     # turn 0: stand still


def test_terminated_when_the_player_is_gone_truncated_at_the_limit():
    env = BeyondGridEnv("MouseCats")
    env.reset(seed=3)
    te = tr = False
    n = 0
    while not (te or tr):
        _, _, te, tr, info = env.step(32)          # stand still: the cats catch it
        n += 1
    st, p = env.ep.state, env.game.player_index
    assert te and not tr and not any(st.tpl[o] == p for o in st.objects()) and n < env.frames
    env = BeyondGridEnv("Chase", frames=25)
    env.reset(seed=3)
    for _k in range(25):
        _, _, te, tr, info = env.step(0)
    assert tr and not te and info["frame"] == 25


def test_seeds_pick_levels():
    env = BeyondGridEnv("Pathfinding", frames=SHORT)
    a, ia = env.reset(seed=5)
    b, ib = env.reset(seed=5)
    assert ia["game_seed"] == ib["game_seed"] == 5 and np.array_equal(a, b)
    assert env.ep.state.same_as(env.game.initial_state(5))
    _, ic = env.reset(seed=-7)
    assert ic["game_seed"] >= 0
    env.reset(seed=11)
    _, i1 = env.reset()
    env.reset(seed=11)
    _, i2 = env.reset()
    assert i1["game_seed"] == i2["game_seed"]            # unseeded resets follow np_random


def test_frame_skip_sums_rewards():
    env = BeyondGridEnv("MouseCats", frames=100, frame_skip=4)
    env.reset(seed=3)
    _, r, *_ , info = env.step(0)
    assert info["frame"] == 4 and r == 4.0


def test_render_rgb_array():
    env = gym.make("beyond_grid/Vacuum-v0", frames=SHORT, render_mode="rgb_array")
    env.reset(seed=3)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3


# --- VecEnvs (Stable-Baselines3) ---------------------------------------------------------------

def _roll(venv, steps=60):
    rng = np.random.default_rng(0)
    venv.reset()
    out = []
    for _ in range(steps):
        o, r, d, _infos = venv.step(rng.integers(0, USE, size=venv.num_envs))
        out.append((o.copy(), r.copy(), d.copy()))
    venv.close()
    return out


def test_vec_envs_agree_after_fork():
    """Batched, sharded (fork) and SubprocVecEnv (fork) step the same episodes,
    also when the parent cast rays before forking (lazy pybullet client)."""
    _sb3()
    from beyond_grid.envs.core import get_game
    from beyond_grid.envs.vec import make_vec_env
    get_game("Pathfinding").episode(3, None, frames=20).run()     # the parent connects pybullet
    ref = _roll(make_vec_env("Pathfinding", 3, "batched", seed=9, frames=25))
    for kind in ("sharded", "subproc"):
        got = _roll(make_vec_env("Pathfinding", 3, kind, workers=2, seed=9, frames=25))
        for (o1, r1, d1), (o2, r2, d2) in zip(ref, got):
            assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
    assert any(d.any() for _, _, d in ref)                          # resets were exercised


def test_sharded_worker_errors_reach_the_parent():
    _sb3()
    from beyond_grid.envs.vec import make_vec_env
    venv = make_vec_env("Chase", 2, "sharded", workers=2, seed=1, frames=10)
    try:
        venv.reset()
        assert venv.env_method("action_masks")[0].shape == (N_ACTIONS,)
        assert venv.get_attr("game_seed") == [1, 2]           # VecEnv.seed(1): seeds 1, 2
        with pytest.raises(RuntimeError, match="worker failed"):
            venv.env_method("no_such_method")
    finally:
        venv.close()


def test_batched_vec_env_monitor_info_and_masks():
    _sb3()
    from beyond_grid.envs.vec import make_vec_env
    venv = make_vec_env("Dodgeball", 2, "batched", seed=1, frames=10)
    venv.reset()
    assert venv.env_method("action_masks")[0][USE]
    for _ in range(10):
        _, _, d, infos = venv.step(np.zeros(2, dtype=np.int64))
    assert d.all() and all("episode" in i and "terminal_observation" in i for i in infos)
    assert infos[0]["episode"]["l"] == 10
    venv.close()


# --- PettingZoo ----------------------------------------------------------------------------------

def test_football_parallel_env_api():
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
    env = E.parallel_env("Football", frames=60)
    assert env.possible_agents == [f"playera_{k}" for k in range(5)] + [f"playerb_{k}" for k in range(5)]
    parallel_api_test(env, num_cycles=80)
    parallel_seed_test(lambda: E.parallel_env("Football", frames=60))
    api_test(E.aec_env("Football", frames=60), num_cycles=20)


def test_single_agent_games_give_one_agent_parallel_envs():
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import parallel_api_test
    env = E.parallel_env("MouseCats", frames=30)
    assert env.possible_agents == ["mouse_0"]
    parallel_api_test(env, num_cycles=40)


def test_parallel_env_determinism_500_steps():
    pytest.importorskip("pettingzoo")

    def play():
        env = E.parallel_env("Football", frames=500)
        obs, _ = env.reset(seed=4)
        rng = np.random.default_rng(1)
        trace = []
        for _ in range(500):
            acts = {a: int(rng.integers(0, N_ACTIONS)) for a in env.agents}
            obs, rew, _term, _trunc, _ = env.step(acts)
            trace.append(({a: o.copy() for a, o in obs.items()}, dict(rew)))
        assert not env.agents                              # truncated at frame 500
        return trace
    a, b = play(), play()
    for (o1, r1), (o2, r2) in zip(a, b):
        assert r1 == r2 and o1.keys() == o2.keys()
        assert all(np.array_equal(o1[k], o2[k]) for k in o1)


def test_parallel_env_rewards_are_zero_sum_and_peer_scripts_untouched():
    pytest.importorskip("pettingzoo")
    env = E.parallel_env("Football", frames=50)
    env.reset(seed=3)
    _, rew, *_ = env.step({a: 0 for a in env.agents})
    assert sum(rew.values()) == 0.0
    shared = E.get_game("Football")
    assert shared.T[shared.spec.template_names.index("PlayerA")].script is not env._dispatch


# --- PPO ---------------------------------------------------------------------------------------------

def test_ppo_trains_evaluates_saves_and_reloads(tmp_path):
    _sb3()
    pytest.importorskip("sb3_contrib")
    import json

    from beyond_grid_apps import ppo
    out = tmp_path / "run"
    common = ["--envs", "2", "--vec", "batched", "--n-steps", "32", "--episode-frames", "60",
              "--eval-seeds", "2", "--eval-frames", "60", "--quiet", "--out", str(out)]
    assert ppo.main(["Dodgeball", "--frames", "128", "--eval-every", "64"] + common) == 0
    res = json.loads((out / "result.json").read_text())
    assert res["frames"] >= 128 and len(res["curve"]) >= 2
    assert (out / "curve.png").stat().st_size > 0 and (out / "model.zip").exists()
    assert ppo.main(["Dodgeball", "--frames", "64", "--load", str(out / "model.zip")] + common) == 0
    res2 = json.loads((out / "result.json").read_text())
    assert res2["frames"] >= res["frames"] + 64                       # continued from the saved steps


def test_ppo_successive_halving(tmp_path):
    _sb3()
    pytest.importorskip("sb3_contrib")
    import json

    from beyond_grid_apps import ppo
    out = tmp_path / "tune"
    args = ["Chase", "--frames", "1200", "--tune", "--tune-seeds", "1", "--envs", "2", "--vec",
            "batched", "--episode-frames", "40", "--eval-seeds", "2", "--eval-frames", "40",
            "--quiet", "--out", str(out)]
    assert ppo.main(args) == 0
    res = json.loads((out / "result.json").read_text())
    rounds = [t["round"] for t in res["tuning"]]
    assert rounds.count(0) == 8 and rounds.count(1) == 4 and rounds.count(2) == 2
    assert res["tuned"] and res["hyperparameters"]["n_steps"] in ppo.TUNE_GRID["n_steps"]


def test_ppo_parser():
    from beyond_grid_apps import ppo
    a = ppo.build_parser().parse_args(["MouseCats"])
    assert a.frames == 2e5 and a.envs == 8 and not a.tune
