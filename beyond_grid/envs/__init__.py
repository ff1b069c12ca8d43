"""Deep-RL interfaces to the 14 games (docs/rl.md).

* `gymnasium.make("beyond_grid/<Game>-v0", frames=..., frame_skip=...,
  render_mode="rgb_array")`: every game as a single-agent env
  (`BeyondGridEnv`), registered when this package is imported (Gymnasium
  1.x no longer loads plugin entry points by itself: import
  `beyond_grid.envs`, or name the module in the id,
  `gymnasium.make("beyond_grid.envs:beyond_grid/MouseCats-v0")`);
* `make_vec_env(game, n_envs, kind="batched"|"subproc")`: SB3 VecEnvs
  (`beyond_grid.envs.vec`);
* `parallel_env(game)`, `aec_env(game)`: PettingZoo multi-agent envs
  (`beyond_grid.envs.multi`);
* `beyond_grid_apps.ppo.main(argv)`: MaskablePPO training.
"""
from __future__ import annotations

from beyond_grid.envs.core import (
    N_ACTIONS,
    N_DIRS,
    ORDER,
    USE,
    BeyondGridEnv,
    Observer,
    get_game,
)

NAMESPACE = "beyond_grid"


def game_list() -> list[str]:
    from beyond_grid.registry import game_names
    return game_names()


def env_id(game: str) -> str:
    return f"{NAMESPACE}/{game}-v0"


def register_envs() -> None:
    """Register `beyond_grid/<Game>-v0` for every game (idempotent; also the
    `gymnasium.envs` entry point)."""
    import gymnasium as gym
    for name in game_list():
        eid = env_id(name)
        if eid in gym.registry:
            continue
        gym.register(id=eid, entry_point="beyond_grid.envs.core:BeyondGridEnv",
                     kwargs={"game": name}, disable_env_checker=False)


def make_vec_env(*args, **kwargs):
    from beyond_grid.envs.vec import make_vec_env as _make
    return _make(*args, **kwargs)


def parallel_env(game: str, **kwargs):
    from beyond_grid.envs.multi import BeyondGridParallelEnv
    return BeyondGridParallelEnv(game, **kwargs)


def aec_env(game: str, **kwargs):
    from pettingzoo.utils.conversions import parallel_to_aec
    return parallel_to_aec(parallel_env(game, **kwargs))


register_envs()

__all__ = [
    "N_ACTIONS",
    "N_DIRS",
    "ORDER",
    "USE",
    "BeyondGridEnv",
    "Observer",
    "aec_env",
    "env_id",
    "game_list",
    "get_game",
    "make_vec_env",
    "parallel_env",
    "register_envs",
]
