"""A game as a PettingZoo ParallelEnv: every policy-driven character an agent.

Agents: every object of the player's template and of each *peer* template
(one with a script whose sensors include every sensor of the player's: in
Football, team A's PlayerA), named `<template>_<k>` (lower case, PettingZoo's
convention) in index order (Football: playera_0..4, playerb_0..4). A game
with one such object (the 13 others) gives a one-agent env. Each agent has
the single-agent spaces (`beyond_grid.envs.core`): its observation reads the
player's sensor names through its own template's sensors (PlayerA's `home`
is GoalA, its `goal` GoalB), its action is Discrete(65) with
`action_masks(agent)` (also `infos[agent]["action_mask"]`, int8 as
Gymnasium's `sample(mask=...)` wants). Rewards are zero-sum: the frame's
score increase for the player template's agents, its negation for the
peers'. An agent whose object is gone is terminated; everyone is truncated
at the frame limit.

The env's episodes run a dispatcher (the agent's action for agents, the
template's own script otherwise) as the player's policy and, through
`Game.episode(..., scripts=...)`, in place of each peer template's script;
the game itself is the process's shared one (`get_game`), unchanged.
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np
from pettingzoo import ParallelEnv

from beyond_grid.engine import Episode, Game
from beyond_grid.envs.core import (
    CACHE_STATES,
    PASS,
    TRAIN_SEED_BASE,
    TRAIN_SEEDS,
    Observer,
    get_game,
    map_seed,
)


def peer_templates(game: Game) -> list[int]:
    """The player's template and those that mirror it (see the module doc)."""
    spec = game.spec
    p = game.player_index
    ptpl = spec.player_template
    want = {(s.name, getattr(s.type, "value", str(s.type))) for s in ptpl.sensors}
    out = [p]
    if not want:
        return out
    for t in spec.templates:
        if t.index == p or t.script is None:
            continue
        have = {(s.name, getattr(s.type, "value", str(s.type))) for s in t.sensors}
        if want <= have:
            out.append(t.index)
    return sorted(out)


class BeyondGridParallelEnv(ParallelEnv):
    metadata: ClassVar[dict] = {"name": "beyond_grid_parallel_v0", "render_modes": ["rgb_array"],
                "is_parallelizable": True, "render_fps": 60}

    def __init__(self, game: str = "Football", frames: int | None = None,
                 render_mode: str | None = None):
        self.game = get_game(game)
        spec = self.game.spec
        self.name = spec.name
        self.frames = int(spec.frames if frames is None else frames)
        self.render_mode = render_mode
        self.templates = peer_templates(self.game)
        names = [s.name for s in spec.player_template.sensors]
        self.observers = {t: Observer(self.game, t, names) for t in self.templates}
        self._scripts = {t: self.game.script(t) for t in self.templates}
        self._peers = {t: self._dispatch for t in self.templates if t != self.game.player_index}
        st = self.game.initial_state(spec.seeds[0])
        self.possible_agents = self._name_objects(st)[0]
        self.agents: list[str] = []
        self._obj: dict[str, int] = {}
        self._tpl: dict[str, int] = {}
        self._by_obj: dict[int, str] = {}
        self._actions: dict[int, int] = {}
        self.ep: Episode | None = None
        self.game_seed: int | None = None
        self._rng = np.random.default_rng()
        self._painter = None

    def _name_objects(self, st):
        names, objs, tpls = [], {}, {}
        for t in self.templates:
            tname = self.game.spec.templates[t].name.lower()
            mine = [o for o in st.objects() if int(st.tpl[o]) == t]
            for k, o in enumerate(mine):
                a = f"{tname}_{k}"
                names.append(a)
                objs[a] = o
                tpls[a] = t
        return names, objs, tpls

    # spaces: the same object each call (one per template, held by its Observer)
    def observation_space(self, agent):
        return self.observers[self._agent_template(agent)].observation_space

    def action_space(self, agent):
        return self.observers[self._agent_template(agent)].action_space

    def _agent_template(self, agent: str) -> int:
        tname = agent.rsplit("_", 1)[0]
        return [n.lower() for n in self.game.spec.template_names].index(tname)

    def action_masks(self, agent: str) -> np.ndarray:
        return self.observers[self._agent_template(agent)].mask.copy()

    # the engine's hooks
    def _dispatch(self, rt, me, binders=()):
        a = self._actions.get(me)
        if a is not None:
            hx, hy = rt.heading(me)
            return Observer.action(a, hx, hy)
        s = self._scripts.get(rt.template_of(me))
        return s(rt, me, binders) if s is not None else PASS

    def _episode(self) -> Episode:
        if self.ep is None:
            raise RuntimeError("call reset() before step()")
        return self.ep

    def _alive(self, agent: str) -> bool:
        sim = self._episode().sim
        o = self._obj[agent]
        return o < len(sim.ALIVE) and sim.ALIVE[o] and sim.TPL[o] == self._tpl[agent]

    def _observe(self, agent: str) -> np.ndarray:
        return self.observers[self._tpl[agent]].observe(self._episode().sim, self._obj[agent])

    def _info(self, agent: str) -> dict:
        ep = self._episode()
        return {"action_mask": self.action_masks(agent).astype(np.int8), "score": float(ep.score),
                "frame": int(ep.frame)}

    def reset(self, seed=None, options=None):
        if seed is not None:
            gs = map_seed(seed)
            self._rng = np.random.default_rng(gs)
        elif options and "game_seed" in options:
            gs = map_seed(options["game_seed"])
        else:
            gs = TRAIN_SEED_BASE + int(self._rng.integers(TRAIN_SEEDS))
        self.game_seed = gs
        self.ep = self.game.episode(gs, self._dispatch, frames=self.frames, scripts=self._peers)
        self.game.trim_caches(CACHE_STATES)
        _names, self._obj, self._tpl = self._name_objects(self.ep.state)
        self.agents = [a for a in self.possible_agents if a in self._obj]
        self._by_obj = {o: a for a, o in self._obj.items()}
        obs = {a: self._observe(a) for a in self.agents}
        return obs, {a: self._info(a) for a in self.agents}

    def step(self, actions):
        if self.ep is None:
            raise RuntimeError("call reset() before step()")
        self._actions = {self._obj[a]: int(act) for a, act in actions.items() if a in self._obj}
        r = self.ep.step()
        self._actions = {}
        p = self.game.player_index
        rewards, terms, truncs, obs, infos = {}, {}, {}, {}, {}
        done = self.ep.done
        for a in self.agents:
            rewards[a] = float(r if self._tpl[a] == p else -r)
            alive = self._alive(a)
            terms[a] = not alive
            truncs[a] = bool(done and alive)
            obs[a] = self._observe(a) if alive else self.observers[self._tpl[a]].zeros()
            infos[a] = self._info(a)
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        """Every agent's observation, concatenated in possible_agents order."""
        parts = []
        for a in self.possible_agents:
            ob = self.observers[self._agent_template(a)]
            parts.append(self._observe(a) if self.ep is not None and a in self._obj and self._alive(a)
                         else ob.zeros())
        return np.concatenate(parts)

    def render(self):
        if self.render_mode != "rgb_array" or self.ep is None:
            return None
        from beyond_grid.render import Painter
        st = self.ep.state
        if self._painter is None or self._painter.level is not st.level:
            self._painter = Painter(self.game.spec, st.level)
        return np.asarray(self._painter.draw(st).convert("RGB"), dtype=np.uint8)

    def close(self):
        self.ep = None
