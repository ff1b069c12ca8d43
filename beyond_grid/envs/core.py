"""A game as a Gymnasium environment (see docs/rl.md).

On the reference engine (`engine="pybullet"`) the env drives the engine
through its public hook: `Game.episode(seed, policy)` with `policy` a plain
function `fn(rt, me, binders) -> action`, which answers for the controlled
object with the decoded agent action and, for any other object of the
player's template (Football's other four PlayerB), with the template's own
file policy. On the native engine (the default) the same rollout is an
agent episode (`NativeGame.agent_episode`: the frame loop takes the
controlled object's action from the env, the others run their script) and
a step is one native call (`NativeEpisode.agent_step`); the two give the
same observations, rewards and ends bit for bit (tests/test_envs_native.py).

Observation (egocentric, float32, every component in [-1, 1]):

* 32 ray distances: how far the player's disc sweeps (`rt.sweep`, the DSL's
  `raydist`) in maxDirection's 32 directions (heading rotated by k*pi/32, in
  the order 0, +1, -1, ..., +15, -15, +16), clipped to the arena's diagonal
  and divided by it;
* for every object-valued sensor of the player: exists (0/1), centre
  distance / diagonal (clipped to 1), and the direction to it in the agent's
  frame (cos, sin; x along the heading, y to its left); zeros when none;
* every bool sensor as 0/1; a float sensor as x / (1 + |x|); a vector
  sensor in the agent's frame, squashed the same way (list, template, tile
  and action sensors are not observed);
* in games with tiles: 32 tile probes, 1 where `(tile v)` holds for the
  unit vector v of each of the 32 directions (the surface tile at distance 1
  is in the grid and "E").

Action: Discrete(65): a < 32 `go` toward direction a, 32 <= a < 64 `turn`
toward direction a - 32 (turn 0 stands still), 64 `use` (masked by
`action_masks()` where the player has no onUse).
"""
from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - the rl/dev extras install it
    raise ImportError("beyond_grid.envs needs gymnasium: pip install 'beyond-grid[rl]'") from exc

from beyond_grid.engine import Episode, Game
from beyond_grid.engines import DEFAULT_ENGINE, load_game
from beyond_grid.native.state import FHX, FHY, FX, FY, decode_value
from dsl.grammar import DIRECTION_ORDER, DIRECTION_STEP, NUM_RAYS
from dsl.runtime import NONE, PASS

N_DIRS = NUM_RAYS
USE = 2 * N_DIRS                     # the use action's index
N_ACTIONS = USE + 1
ORDER = list(DIRECTION_ORDER)       # the observation's rays, in maxDirection's order
OFFSETS = np.array(ORDER, dtype=float) * DIRECTION_STEP
COS = np.cos(OFFSETS)
SIN = np.sin(OFFSETS)
TRAIN_SEED_BASE = 1_000_000          # unseeded resets draw from [base, base + train_seeds)
TRAIN_SEEDS = 10_000
CACHE_STATES = 256                   # per-seed levels/worlds/states kept per Game

_GAMES: dict[tuple[str, str], Game] = {}


def get_game(name: str, engine: str = DEFAULT_ENGINE) -> Game:
    """One compiled Game per game, engine and process (shared by its envs)."""
    key = (name.lower(), engine)
    g = _GAMES.get(key)
    if g is None:
        g = _GAMES[key] = cast(Game, load_game(name, engine=engine))
    return g


def map_seed(seed: int) -> int:
    """Any int -> a game seed (non-negative ints are used as they are)."""
    seed = int(seed)
    return seed if 0 <= seed < (1 << 63) else seed % (1 << 63)


class Observer:
    """The observation and action codec for one template's objects: the
    player template's sensor layout (`names`) read through `template`'s
    own slots (the same names; Football's PlayerA has PlayerB's)."""

    def __init__(self, game: Game, template: int | None = None, names=None):
        spec = game.spec
        self.game = game
        self.player = game.player_index
        self.template = self.player if template is None else template
        ptpl = spec.player_template
        tspec = spec.templates[self.template]
        by_name = {s.name: s for s in tspec.sensors}
        names = [s.name for s in ptpl.sensors] if names is None else list(names)
        self.fields: list[tuple[str, str, int]] = []      # (name, kind, slot)
        for name in names:
            s = by_name[name]
            kind = getattr(s.type, "value", str(s.type))
            if kind in ("object", "bool", "float", "vector"):
                self.fields.append((name, kind, s.slot))
        info = game.T[self.template]
        self.sensor_fns = info.sensors                      # (slot, fn), in order
        self.tiles = bool(spec.tiles)
        self.diag = math.hypot(game.width, game.height)
        size = N_DIRS
        self.labels = [f"ray{k:+d}" for k in ORDER]
        for name, kind, _ in self.fields:
            if kind == "object":
                size += 4
                self.labels += [f"{name}.exists", f"{name}.dist", f"{name}.cos", f"{name}.sin"]
            elif kind == "vector":
                size += 2
                self.labels += [f"{name}.fwd", f"{name}.left"]
            else:
                size += 1
                self.labels.append(name)
        if self.tiles:
            size += N_DIRS
            self.labels += [f"tile{k:+d}" for k in ORDER]
        self.size = size
        self.has_use = info.on_use is not None
        self.mask = np.ones(N_ACTIONS, dtype=bool)
        self.mask[USE] = self.has_use
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)
        self.action_space = spaces.Discrete(N_ACTIONS)

    def zeros(self) -> np.ndarray:
        return np.zeros(self.size, dtype=np.float32)

    def observe(self, sim, me: int, out: np.ndarray | None = None) -> np.ndarray:
        """`me`'s observation in the live Sim (between frames)."""
        obs = self.zeros() if out is None else out
        if me < 0 or me >= len(sim.ALIVE) or not sim.ALIVE[me]:
            obs[:] = 0.0
            return obs
        hx, hy = sim.heading(me)
        px, py = sim.pos(me)
        ux = hx * COS - hy * SIN
        uy = hx * SIN + hy * COS
        diag = self.diag
        d = np.asarray(sim.sweep(me, ux, uy), dtype=float)
        obs[:N_DIRS] = np.clip(d, 0.0, diag) / diag
        k = N_DIRS
        if self.fields:
            k = self._features(obs, k, self._sensors(sim, me), sim.ALIVE, sim.pos, hx, hy, px, py)
        if self.tiles:
            surface = sim.surface
            for j in range(N_DIRS):
                obs[k + j] = 1.0 if surface(px + float(ux[j]), py + float(uy[j])) == "E" else 0.0
        return obs

    def _features(self, obs: np.ndarray, k: int, values, alive, pos, hx: float, hy: float, px: float,
                  py: float) -> int:
        """The sensors' features into obs[k:]; the index after them. values:
        the sensors' values by slot (Python's); alive, pos(o): the objects."""
        diag = self.diag
        for _name, kind, slot in self.fields:
            v = values[slot]
            if kind == "object":
                if v is None or v < 0 or v >= len(alive) or not alive[v]:
                    obs[k:k + 4] = 0.0
                else:
                    qx, qy = pos(v)
                    dx, dy = qx - px, qy - py
                    r = math.hypot(dx, dy)
                    c, s = ((dx * hx + dy * hy) / r, (dy * hx - dx * hy) / r) if r > 0 else (1.0, 0.0)
                    obs[k] = 1.0
                    obs[k + 1] = min(r / diag, 1.0)
                    obs[k + 2] = c
                    obs[k + 3] = s
                k += 4
            elif kind == "vector":
                vx, vy = v if v is not None else (0.0, 0.0)
                f = vx * hx + vy * hy
                l = vy * hx - vx * hy
                obs[k] = _squash(f)
                obs[k + 1] = _squash(l)
                k += 2
            elif kind == "bool":
                obs[k] = 1.0 if v else 0.0
                k += 1
            else:
                obs[k] = _squash(float(v or 0.0))
                k += 1
        return k

    # --- the native engine's side (a NativeEpisode from NativeGame.agent_episode) -------------------
    def native_buffers(self, ep) -> tuple:
        """(ux, uy, d, tiles, values, out): what `NativeEpisode.agent_step`
        fills for `observe_native`, for this observer's episodes."""
        S = ep.native_state().sto.shape[1]
        return (np.empty(N_DIRS), np.empty(N_DIRS), np.empty(N_DIRS), np.empty(N_DIRS) if self.tiles else None,
                np.empty((2 * S, 2)) if self.fields else None, np.zeros(5))

    def observe_native(self, ep, me: int, buf: tuple) -> np.ndarray:
        """`observe` for a native agent episode: the same observation, bit
        for bit (tests/test_envs_native.py), from the sweeps, tile probes
        and sensors `ep.agent_step` just computed natively into `buf`; the
        features are `observe`'s own."""
        obs = self.zeros()
        w = ep.native_state()
        F, alive = w.F, w.alive
        if me < 0 or me >= len(alive) or not alive[me]:
            return obs
        hx, hy = float(F[FHX, me]), float(F[FHY, me])
        px, py = float(F[FX, me]), float(F[FY, me])
        _, _, d, tiles, values, _ = buf
        diag = self.diag
        obs[:N_DIRS] = np.clip(d, 0.0, diag) / diag
        k = N_DIRS
        if self.fields:
            decoded = {slot: decode_value(kind, float(values[slot, 0]), float(values[slot, 1]))
                        for _name, kind, slot in self.fields}
            k = self._features(obs, k, decoded, alive, lambda o: (float(F[FX, o]), float(F[FY, o])),
                               hx, hy, px, py)
        if tiles is not None:
            obs[k:k + N_DIRS] = tiles
        return obs

    def _sensors(self, sim, me: int) -> list:
        """`me`'s sensors evaluated now, in order, as the engine does before its
        turn; its storage is left as it was."""
        store = sim.storage[me]
        saved = list(store)
        try:
            for slot, fn in self.sensor_fns:
                store[slot] = fn(sim, me, ())
            return list(store)
        finally:
            store[:] = saved

    @staticmethod
    def action_parts(a: int):
        """(bnf, use, c, s, turn): agent action a as the native episode's
        `act` takes it (the action is (bnf, use, hx c - hy s, hx s + hy c)
        facing (hx, hy), or (bnf, use, 0, 0) without turn: `action`)."""
        a = int(a)
        if a >= USE:
            return 0, True, 0.0, 0.0, False
        j = a % N_DIRS
        return (1 if a < N_DIRS else 0), False, float(COS[j]), float(SIN[j]), True

    @staticmethod
    def action(a: int, hx: float, hy: float):
        """The engine action (bnf, use, vx, vy) for agent action a, facing (hx, hy)."""
        bnf, use, c, s, turn = Observer.action_parts(a)
        if not turn:
            return (bnf, use, 0.0, 0.0)
        return (bnf, use, float(hx * c - hy * s), float(hx * s + hy * c))


def _squash(x: float) -> float:
    if not math.isfinite(x):
        return 0.0 if math.isnan(x) else math.copysign(1.0, x)
    return x / (1.0 + abs(x))


class BeyondGridEnv(gym.Env):
    """One game as a single-agent Gymnasium env; see the module docstring.

    kwargs: `game` (name), `frames` (the episode's frame limit; the game's by
    default), `frame_skip` (frames per action, rewards summed; 1), `seeds`
    (the pool unseeded resets draw from; a fixed training range by default),
    `render_mode` ("rgb_array"), `engine` ("native", the default, or
    "pybullet": the same observations, rewards and ends, bit for bit)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}  # noqa: RUF012 - gymnasium's own shape

    def __init__(self, game: str = "MouseCats", frames: int | None = None, frame_skip: int = 1,
                 seeds=None, render_mode: str | None = None, engine: str = DEFAULT_ENGINE):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.game = get_game(game, engine)
        # the native engine plays an agent episode (NativeGame.agent_episode); the
        # reference calls this env's _policy for every player object
        self.native = hasattr(self.game, "agent_episode")
        self._buf: tuple | None = None          # the native engine's observation buffers
        if self.native:
            from beyond_grid.native.observe import announce_compile
            announce_compile()
        self.spec_ = self.game.spec
        self.name = self.spec_.name
        self.frames = int(self.spec_.frames if frames is None else frames)
        self.frame_skip = max(1, int(frame_skip))
        self.seeds = None if seeds is None else [int(s) for s in seeds]
        self.render_mode = render_mode
        self.obs = Observer(self.game)
        self.observation_space = self.obs.observation_space
        self.action_space = self.obs.action_space
        self._script = self.game.script(self.game.player_index)
        self._pending = 0
        self._me = NONE
        self.ep: Episode | None = None
        self.game_seed: int | None = None
        self._painter: Any = None
        self._painter_level = None

    # --- the hook the engine calls for every object of the player's template ----------
    def _policy(self, rt, me, binders=()):
        if me == self._me:
            hx, hy = rt.heading(me)
            return Observer.action(self._pending, hx, hy)
        s = self._script
        return s(rt, me, binders) if s is not None else PASS

    def _episode(self) -> Episode:
        if self.ep is None:
            raise RuntimeError("call reset() before step()")
        return self.ep

    def _controlled(self) -> int:
        objs = self._episode().sim.objects_of(self.game.player_index)
        return objs[0] if objs else NONE

    # --- gymnasium --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=None if seed is None else map_seed(seed))   # numpy wants >= 0
        if options and "game_seed" in options:
            gs = map_seed(options["game_seed"])
        elif seed is not None:
            gs = map_seed(seed)
        elif self.seeds:
            gs = self.seeds[int(self.np_random.integers(len(self.seeds)))]
        else:
            gs = TRAIN_SEED_BASE + int(self.np_random.integers(TRAIN_SEEDS))
        self.game_seed = gs
        if self.native:
            ep = self.ep = self.game.agent_episode(gs, frames=self.frames)  # type: ignore[attr-defined]
            self.game.trim_caches(CACHE_STATES)
            if self._buf is None:
                self._buf = self.obs.native_buffers(ep)
            return self._observe_native(ep, 0)[0], self._info()
        ep = self.ep = self.game.episode(gs, self._policy, frames=self.frames)
        self.game.trim_caches(CACHE_STATES)
        self._me = self._controlled()
        return self.obs.observe(ep.sim, self._me), self._info()

    def step(self, action):
        if self.native:
            return self._step_native(action)
        ep = self._episode()
        self._pending = int(action)
        reward = 0.0
        for _ in range(self.frame_skip):
            if ep.done:
                break
            self._me = self._controlled()
            reward += ep.step()
        terminated = bool(ep.done and ep.sim.player_count() == 0)
        truncated = bool(ep.done and not terminated)
        self._me = self._controlled() if not terminated else NONE
        obs = self.obs.observe(ep.sim, self._me)
        return obs, float(reward), terminated, truncated, self._info()

    def _step_native(self, action):
        """`step` on the native engine: the frames and the observation's
        native parts in one call (NativeEpisode.agent_step)."""
        ep: Any = self._episode()
        ep.act(*Observer.action_parts(action))
        obs, reward, terminated = self._observe_native(ep, self.frame_skip)
        truncated = bool(ep.done and not terminated)
        return obs, reward, terminated, truncated, self._info()

    def _observe_native(self, ep, frames: int):
        """Up to `frames` frames (0: none, a reset's observation), then the
        observation of the controlled object: (obs, reward, terminated)."""
        buf = self._buf
        assert buf is not None                  # (made at the first reset)
        ux, uy, d, tiles, values, out = buf
        ep.agent_step(frames, COS, SIN, ux, uy, d, tiles, values, out)
        terminated = bool(ep.done and out[3] == 0.0)
        self._me = int(out[4]) if not terminated else NONE
        return self.obs.observe_native(ep, self._me, buf), float(out[2]), terminated

    def _info(self) -> dict[str, Any]:
        ep = self._episode()
        return {"score": float(ep.score), "frame": int(ep.frame), "game_seed": self.game_seed}

    def action_masks(self) -> np.ndarray:
        return self.obs.mask.copy()

    def render(self):
        if self.render_mode != "rgb_array" or self.ep is None:
            return None
        from beyond_grid.render import Painter
        state = self.ep.state
        if self._painter is None or self._painter_level is not state.level:
            self._painter = Painter(self.spec_, state.level)
            self._painter_level = state.level
        return np.asarray(self._painter.draw(state).convert("RGB"), dtype=np.uint8)

    def close(self):
        self.ep = None
        self._painter = None
