"""Stable-Baselines3 VecEnvs over the games (docs/rl.md).

* `BatchedVecEnv`: many episodes stepped in one process, observations written
  into one preallocated array, auto-reset, Monitor-style `info["episode"]`
  at every episode's end, `action_masks()` for MaskablePPO;
* `ShardedVecEnv`: `workers` forked processes, each stepping a BatchedVecEnv
  over its share of the episodes (one pipe round trip per worker per step;
  a step's info dicts come back only for the episodes that ended, with
  `episode` and `terminal_observation`; the others are empty);
* `make_vec_env(game, n_envs, kind=..., workers=...)`: those, or SB3's
  `SubprocVecEnv` (one forked process per episode, each env in a Monitor).

Forking is safe: the engine's pybullet client is made lazily per process
and `beyond_grid.world` bumps a generation in every forked child, so a child
connects its own client on its first ray (`tests/test_envs.py` checks a
child of a parent that already cast rays).
"""
from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from beyond_grid.envs.core import BeyondGridEnv


class BatchedVecEnv(VecEnv):
    """`n_envs` BeyondGridEnvs stepped in turn in this process."""

    def __init__(self, game: str, n_envs: int, seed: int | None = None, **env_kwargs):
        self.envs = [BeyondGridEnv(game, **env_kwargs) for _ in range(n_envs)]
        e0 = self.envs[0]
        super().__init__(n_envs, e0.observation_space, e0.action_space)
        self.render_mode = e0.render_mode
        self._obs = np.zeros((n_envs, e0.obs.size), dtype=np.float32)
        self._rews = np.zeros(n_envs, dtype=np.float32)
        self._dones = np.zeros(n_envs, dtype=bool)
        self._actions = np.zeros(n_envs, dtype=np.int64)
        self._ep_ret = np.zeros(n_envs)
        self._ep_len = np.zeros(n_envs, dtype=np.int64)
        self._t0 = time.time()
        if seed is not None:
            self.seed(seed)

    def reset(self):
        for i, env in enumerate(self.envs):
            opts = self._options[i]
            obs, self.reset_infos[i] = env.reset(seed=self._seeds[i], options=opts or None)
            self._obs[i] = obs
        self._ep_ret[:] = 0.0
        self._ep_len[:] = 0
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self):
        infos: list[dict[str, Any]] = []
        for i, env in enumerate(self.envs):
            obs, r, term, trunc, info = env.step(int(self._actions[i]))
            self._rews[i] = r
            self._ep_ret[i] += r
            self._ep_len[i] += 1
            done = term or trunc
            self._dones[i] = done
            if done:
                info = dict(info)
                info["TimeLimit.truncated"] = bool(trunc and not term)
                info["terminal_observation"] = obs
                info["episode"] = {"r": float(self._ep_ret[i]), "l": int(self._ep_len[i]),
                                   "t": round(time.time() - self._t0, 6)}
                self._ep_ret[i] = 0.0
                self._ep_len[i] = 0
                obs, self.reset_infos[i] = env.reset()
            self._obs[i] = obs
            infos.append(info)
        return self._obs.copy(), self._rews.copy(), self._dones.copy(), infos

    def action_masks(self) -> np.ndarray:
        return np.stack([e.action_masks() for e in self.envs])

    def close(self) -> None:
        for e in self.envs:
            e.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [e.render() for e in self.envs]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            setattr(self.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self.envs[i], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


# --- forked shards of batched envs ---------------------------------------------------------

class _Failed:
    """A worker's exception, sent back to be raised in the parent."""

    def __init__(self, text: str):
        self.text = text


def _serve(venv, cmd, data):
    if cmd == "step":                # infos only where an episode ended (the pipe's main cost)
        venv.step_async(data)
        obs, rews, dones, infos = venv.step_wait()
        return obs, rews, dones, {i: infos[i] for i in np.flatnonzero(dones).tolist()}
    if cmd == "reset":
        seeds, options = data
        venv._seeds = list(seeds)
        venv._options = list(options)
        obs = venv.reset()
        return obs, venv.reset_infos
    if cmd == "call":
        name, args, kwargs, idx = data
        return venv.env_method(name, *args, indices=idx, **kwargs)
    if cmd == "get":
        name, idx = data
        return venv.get_attr(name, idx)
    if cmd == "set":
        name, value, idx = data
        venv.set_attr(name, value, idx)
        return None
    raise ValueError(f"unknown command {cmd!r}")


def _worker(remote, parent_remote, game, n, env_kwargs):
    import traceback
    parent_remote.close()
    venv = BatchedVecEnv(game, n, **env_kwargs)
    try:
        while True:
            cmd, data = remote.recv()
            if cmd == "close":
                venv.close()
                remote.close()
                break
            try:
                out = _serve(venv, cmd, data)
            except Exception:  # noqa: BLE001 - reported to the parent
                out = _Failed(traceback.format_exc())
            try:
                remote.send(out)
            except Exception:  # noqa: BLE001 - e.g. an unpicklable attribute
                remote.send(_Failed(traceback.format_exc()))
    except (KeyboardInterrupt, EOFError):
        pass


def _recv(remote):
    got = remote.recv()
    if isinstance(got, _Failed):
        raise RuntimeError("a ShardedVecEnv worker failed:\n" + got.text)  # noqa: TRY004 - not a type error
    return got


class ShardedVecEnv(VecEnv):
    """`n_envs` episodes over `workers` forked processes, each a BatchedVecEnv."""

    def __init__(self, game: str, n_envs: int, workers: int = 2, seed: int | None = None,
                 start_method: str = "fork", **env_kwargs):
        workers = max(1, min(int(workers), n_envs))
        sizes = [n_envs // workers + (1 if k < n_envs % workers else 0) for k in range(workers)]
        self.sizes = sizes
        self.bounds = np.cumsum([0] + sizes)
        ctx: Any = mp.get_context(start_method)
        self.remotes, self.procs = [], []
        for n in sizes:
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_worker, args=(child, parent, game, n, env_kwargs), daemon=True)
            p.start()
            child.close()
            self.remotes.append(parent)
            self.procs.append(p)
        probe = BeyondGridEnv(game, **env_kwargs)
        self._mask = probe.action_masks()
        self._probe = probe
        super().__init__(n_envs, probe.observation_space, probe.action_space)
        self.render_mode = probe.render_mode
        self.closed = False
        if seed is not None:
            self.seed(seed)

    def _slices(self):
        return [slice(self.bounds[k], self.bounds[k + 1]) for k in range(len(self.remotes))]

    def reset(self):
        for r, sl in zip(self.remotes, self._slices()):
            r.send(("reset", (self._seeds[sl], self._options[sl])))
        obs, infos = [], []
        for r in self.remotes:
            o, inf = _recv(r)
            obs.append(o)
            infos.extend(inf)
        self.reset_infos = infos
        self._reset_seeds()
        self._reset_options()
        return np.concatenate(obs)

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions).reshape(self.num_envs)
        for r, sl in zip(self.remotes, self._slices()):
            r.send(("step", actions[sl]))

    def step_wait(self):
        obs, rews, dones, infos = [], [], [], []
        for r in self.remotes:
            o, rw, d, inf = _recv(r)
            obs.append(o)
            rews.append(rw)
            dones.append(d)
            infos.extend(inf.get(i, {}) for i in range(len(d)))
        return np.concatenate(obs), np.concatenate(rews), np.concatenate(dones), infos

    def action_masks(self) -> np.ndarray:
        return np.stack([self._mask] * self.num_envs)

    def _route(self, indices):
        """Per worker: the local indices among `indices`."""
        out = [[] for _ in self.remotes]
        for i in self._get_indices(indices):
            k = int(np.searchsorted(self.bounds, i, side="right") - 1)
            out[k].append(i - int(self.bounds[k]))
        return out

    def _gather(self, cmd, make, indices):
        routes = self._route(indices)
        sent = []
        for r, loc in zip(self.remotes, routes):
            if loc:
                r.send((cmd, make(loc)))
                sent.append(r)
        res = []
        for r in sent:
            got = _recv(r)
            if got is not None:
                res.extend(got)
        return res

    def has_attr(self, attr_name: str) -> bool:
        return hasattr(self._probe, attr_name)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return self._gather("get", lambda loc: (attr_name, loc), indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self._gather("set", lambda loc: (attr_name, value, loc), indices)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        if method_name == "action_masks":          # static per game: no round trip
            return [self._mask] * len(list(self._get_indices(indices)))
        return self._gather("call", lambda loc: (method_name, method_args, method_kwargs, loc), indices)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return self.env_method("render")

    def close(self) -> None:
        if self.closed:
            return
        for r in self.remotes:
            try:
                r.send(("close", None))
            except (BrokenPipeError, EOFError):
                pass
        for p in self.procs:
            p.join(timeout=5)
        self.closed = True


def make_vec_env(game: str, n_envs: int = 8, kind: str = "batched", workers: int | None = None,
                 seed: int | None = None, **env_kwargs) -> VecEnv:
    """An SB3 VecEnv of `n_envs` episodes of `game`. kind: "batched" (one
    process), "sharded" (`workers` forked processes of batched envs, default
    the CPU count), "subproc" (SB3's SubprocVecEnv, fork, one process per
    episode, each in a Monitor)."""
    import os
    if kind == "batched":
        return BatchedVecEnv(game, n_envs, seed=seed, **env_kwargs)
    if kind == "sharded":
        return ShardedVecEnv(game, n_envs, workers=workers or (os.cpu_count() or 1), seed=seed,
                             **env_kwargs)
    if kind == "subproc":
        from stable_baselines3.common.monitor import Monitor
        from stable_baselines3.common.vec_env import SubprocVecEnv

        def make(k):
            def fn():
                return Monitor(BeyondGridEnv(game, **env_kwargs))
            return fn
        venv = SubprocVecEnv([make(k) for k in range(n_envs)], start_method="fork")
        if seed is not None:
            venv.seed(seed)
        return venv
    raise ValueError(f"unknown VecEnv kind {kind!r}: batched, sharded or subproc")
