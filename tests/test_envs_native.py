"""The Gymnasium env on the native engine against the reference engine: on
every game, the same seeds and actions give the same observations (bit for
bit), rewards, ends and infos, episode after episode (short frame limits,
so that truncations, terminations and resets come up), with and without
frame skipping; and every episode ends in the same state, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import beyond_grid.envs as E  # noqa: E402 - after the gymnasium importorskip
from beyond_grid.envs.core import BeyondGridEnv  # noqa: E402 - as above
from beyond_grid.native.game import NativeEpisode  # noqa: E402
from tests.test_native_engine import state_hash  # noqa: E402 - the differential test's hash

GAMES = E.game_list()


def _run(env, actions, seeds):
    """Every step's observation (its bytes), reward, ends and info; each
    episode's final state (its hash: every float by its bits) at its end."""
    out = []
    seeds = iter(seeds)
    obs, info = env.reset(seed=next(seeds))
    out.append((obs.tobytes(), info))
    for a in actions:
        obs, r, te, tr, info = env.step(int(a))
        out.append((obs.tobytes(), r, te, tr, info))
        if te or tr:
            out.append(("end", state_hash(env.game, env.ep.state)))
            obs, info = env.reset(seed=next(seeds))
            out.append(("reset", obs.tobytes(), info))
    out.append(("last", state_hash(env.game, env.ep.state)))
    return out


@pytest.mark.parametrize("game", GAMES)
@pytest.mark.parametrize("frame_skip", [1, 3])
def test_native_env_is_the_reference_env(game, frame_skip):
    rng = np.random.default_rng(len(game) * 7 + frame_skip)
    ref = BeyondGridEnv(game, frames=90, frame_skip=frame_skip, engine="pybullet")
    nat = BeyondGridEnv(game, frames=90, frame_skip=frame_skip, engine="native")
    assert nat.native and not ref.native
    mask = ref.action_masks()
    actions = rng.choice(np.flatnonzero(mask), size=240 // frame_skip)
    seeds = [int(s) for s in rng.integers(0, 50, size=len(actions) + 1)]
    got = _run(nat, actions, seeds)
    assert isinstance(nat.ep, NativeEpisode)
    want = _run(ref, actions, seeds)
    assert len(got) == len(want)
    for k, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"{game}: step {k} differs"


@pytest.mark.parametrize("game", ["Football", "Seek", "MouseCats"])
def test_native_env_state_read_mid_episode(game):
    """Reading the episode's state mid-episode hands the native frames over
    to a State (and the next step rebuilds the native view from it): the
    env goes on as the reference's."""
    out = []
    for engine in ("pybullet", "native"):
        env = BeyondGridEnv(game, frames=400, engine=engine)
        rng = np.random.default_rng(5)
        env.reset(seed=7)
        got = []
        for k, a in enumerate(rng.choice(np.flatnonzero(env.action_masks()), size=60)):
            obs, r, te, tr, _ = env.step(int(a))
            got.append((obs.tobytes(), r, te, tr))
            if k % 20 == 10:
                got.append(state_hash(env.game, env.ep.state))
        out.append(got)
    assert out[0] == out[1]
