"""MaskablePPO (sb3-contrib) on one game, as the paper's section 6 baseline.

    python -m beyond_grid_apps.ppo GAME --frames N --envs E [--tune] --out DIR
    (the CLI wires it as `beyond-grid ppo ...`: `main(argv)`)

* frames count simulator frames (an agent step is `--frame-skip` frames);
* `--tune`: successive halving (eta 2) over the grid TUNE_GRID (learning
  rate x n_steps x ent_coef, 8 configurations): every round trains each
  surviving configuration further by the round's share of the budget,
  scores it on `--tune-seeds` fresh seeds (mean score) and keeps the better
  half; the last survivor is the result. Budget: `--frames` in all;
* evaluation like a program's: every `--eval-every` frames the current
  policy (deterministic, masked) plays `--eval-seeds` fresh seeds (the
  game's held-out seeds, 1000.., never trained on: training draws from
  1000000..) and the min and the mean score are recorded
  (DIR/curve.csv, DIR/curve.png, DIR/result.json); the paper used 1000+
  seeds, the default here is sized for a 2-core machine;
* the model is saved as DIR/model.zip; `--load DIR/model.zip` continues
  from it (`--frames 0` only evaluates it).
"""
from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

TUNE_GRID: dict[str, list[Any]] = {"learning_rate": [3e-4, 1e-3], "n_steps": [128, 512], "ent_coef": [0.0, 0.01]}
DEFAULTS: dict[str, Any] = {"learning_rate": 3e-4, "n_steps": 256, "ent_coef": 0.01, "batch_size": 256,
            "n_epochs": 4, "gamma": 0.995, "gae_lambda": 0.95, "clip_range": 0.2}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="beyond-grid ppo",
                                description="Train MaskablePPO on a game and score it like a program.")
    p.add_argument("game", help="game name (e.g. MouseCats)")
    p.add_argument("--frames", type=float, default=2e5, help="simulator frames to train (default 2e5)")
    p.add_argument("--envs", type=int, default=8, help="parallel episodes (default 8)")
    p.add_argument("--vec", choices=("batched", "sharded", "subproc"), default="batched",
                   help="VecEnv: every episode in this process (default: the fastest on a small "
                        "machine), forked shards of batched envs (many cores), or SB3's SubprocVecEnv")
    p.add_argument("--workers", type=int, default=None, help="processes for sharded (default: CPU count)")
    p.add_argument("--frame-skip", type=int, default=1, help="frames per agent action (default 1)")
    p.add_argument("--episode-frames", type=int, default=None,
                   help="cut every episode at this frame (default: the game's limit)")
    p.add_argument("--tune", action="store_true", help="successive halving over TUNE_GRID first")
    p.add_argument("--tune-seeds", type=int, default=4, help="fresh seeds scoring each tuning round")
    p.add_argument("--eval-every", type=float, default=None, help="frames between evaluations (default frames/5)")
    p.add_argument("--eval-seeds", type=int, default=8, help="fresh seeds per evaluation (paper: 1000+)")
    p.add_argument("--eval-frames", type=int, default=None,
                   help="frame limit of evaluation episodes (default: the game's)")
    p.add_argument("--lr", type=float, default=None, help="learning rate (untuned default 3e-4)")
    p.add_argument("--n-steps", type=int, default=None, help="rollout steps per env (default 256)")
    p.add_argument("--ent-coef", type=float, default=None, help="entropy coefficient (default 0.01)")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--load", default=None, help="a saved model.zip to continue from")
    p.add_argument("--out", default="out/ppo", help="output directory (default out/ppo)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


# --- evaluation -----------------------------------------------------------------------------------

def evaluate(model, game: str, seeds, frames=None, frame_skip: int = 1) -> dict:
    """The policy's score on each seed (deterministic, masked), all seeds in
    lockstep with one batched forward pass a step."""
    from beyond_grid.envs.core import BeyondGridEnv
    envs = [BeyondGridEnv(game, frames=frames, frame_skip=frame_skip) for _ in seeds]
    obs = np.stack([e.reset(seed=int(s))[0] for e, s in zip(envs, seeds)])
    mask = np.stack([e.action_masks() for e in envs])
    live = np.ones(len(envs), dtype=bool)
    scores = np.zeros(len(envs))
    while live.any():
        idx = np.flatnonzero(live)
        acts, _ = model.predict(obs[idx], deterministic=True, action_masks=mask[idx])
        for k, a in zip(idx, np.atleast_1d(acts)):
            o, _r, te, tr, info = envs[k].step(int(a))
            obs[k] = o
            if te or tr:
                live[k] = False
                scores[k] = info["score"]
    for e in envs:
        e.close()
    sc = [float(x) for x in scores]
    return {"scores": sc, "min": min(sc), "mean": sum(sc) / len(sc)}


def eval_seeds(game: str, n: int, offset: int = 0) -> list[int]:
    from beyond_grid.envs.core import get_game
    spec = get_game(game).spec
    return list(range(spec.heldout_base + offset, spec.heldout_base + offset + n))


# --- callbacks ----------------------------------------------------------------------------------

def _callbacks(args, total_steps, curve, steps_done=0):
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        def _on_training_start(self):
            self.bar = None
            if not args.quiet:
                from tqdm import tqdm
                self.bar = tqdm(total=int(total_steps * args.frame_skip), unit="frame",
                                desc=f"ppo {args.game}", dynamic_ncols=True, mininterval=1.0,
                                unit_scale=True)
            self.last = self.model.num_timesteps
            self.shown = 0

        def _on_step(self):
            if self.bar is not None:
                n = self.model.num_timesteps
                self.bar.update((n - self.last) * args.frame_skip)
                self.last = n
                if len(curve) != self.shown:
                    self.shown = len(curve)
                    self.bar.set_postfix(min=curve[-1]["min"], mean=round(curve[-1]["mean"], 2),
                                         refresh=False)
            return True

        def _on_training_end(self):
            if self.bar is not None:
                self.bar.close()

    class Evaluate(BaseCallback):
        def __init__(self):
            super().__init__()
            self.every = max(1, int(args.eval_every / args.frame_skip))
            self.next = steps_done + self.every

        def _on_step(self):
            if self.model.num_timesteps >= self.next:
                self.next += self.every
                _record(self.model, args, curve)
            return True

    return [Progress(), Evaluate()]


def _record(model, args, curve):
    t = time.time()
    res = evaluate(model, args.game, eval_seeds(args.game, args.eval_seeds, 0),
                   args.eval_frames, args.frame_skip)
    curve.append({"frames": int(model.num_timesteps * args.frame_skip), "min": res["min"],
                  "mean": res["mean"], "eval_s": round(time.time() - t, 2)})
    _write_curve(Path(args.out), args.game, curve)


def _write_curve(out: Path, game: str, curve) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["frames", "min", "mean", "eval_s"])
        w.writeheader()
        w.writerows(curve)
    plot_curve(curve, out / "curve.png", f"MaskablePPO on {game}: fresh-seed scores")


def plot_curve(curve, path, title: str) -> None:
    """min (green) and mean (yellow) score against frames: matplotlib if it
    is installed, else Pillow."""
    xs = [c["frames"] for c in curve]
    mins = [c["min"] for c in curve]
    means = [c["mean"] for c in curve]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(xs, means, color="#FFA300", marker="o", label="mean")
        ax.plot(xs, mins, color="#16834F", marker="o", label="min")
        if xs and max(xs) > 1e4:
            ax.set_xscale("symlog", linthresh=1e4)      # as the paper's curves
        ax.set_xlabel("frames")
        ax.set_ylabel("score")
        ax.set_title(title)
        ax.legend()
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return
    except ImportError:
        pass
    from PIL import Image, ImageDraw
    W, H, m = 640, 400, 50
    img = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(img)
    d.text((m, 12), title, fill="black")
    d.rectangle([m, m, W - m, H - m], outline="black")
    if xs:
        x0, x1 = 0.0, max(max(xs), 1)
        lo = min(mins + [0.0])
        hi = max(means + mins + [lo + 1.0])

        def pt(x, y):
            return (m + (W - 2 * m) * (x - x0) / (x1 - x0), H - m - (H - 2 * m) * (y - lo) / (hi - lo))
        for ys, col in ((means, (255, 163, 0)), (mins, (22, 131, 79))):
            pts = [pt(x, y) for x, y in zip(xs, ys)]
            if len(pts) > 1:
                d.line(pts, fill=col, width=2)
            for px, py in pts:
                d.ellipse([px - 3, py - 3, px + 3, py + 3], fill=col)
        d.text((m, H - m + 8), f"0 .. {x1:g} frames", fill="black")
        d.text((4, m), f"{hi:g}", fill="black")
        d.text((4, H - m - 10), f"{lo:g}", fill="black")
        d.text((W - m - 110, H - m + 8), "mean", fill=(255, 163, 0))
        d.text((W - m - 60, H - m + 8), "min", fill=(22, 131, 79))
    img.save(path)


# --- training -----------------------------------------------------------------------------------

def _venv(args):
    from beyond_grid.envs.core import TRAIN_SEED_BASE
    from beyond_grid.envs.vec import make_vec_env
    kw = {"frame_skip": args.frame_skip}
    if args.episode_frames:
        kw["frames"] = args.episode_frames
    # seeded resets play game seed k: start inside the training range (1000000..), never on the
    # game's evaluation (3..) or held-out (1000..) seeds
    seed = TRAIN_SEED_BASE + 1000 * int(args.seed)
    return make_vec_env(args.game, args.envs, kind=args.vec, workers=args.workers, seed=seed, **kw)


def _model(args, venv, hp):
    from sb3_contrib import MaskablePPO
    if args.load:
        return MaskablePPO.load(args.load, env=venv, device="cpu")
    n_steps = int(hp["n_steps"])
    batch = min(int(hp.get("batch_size", 256)), n_steps * venv.num_envs)
    return MaskablePPO("MlpPolicy", venv, learning_rate=hp["learning_rate"], n_steps=n_steps,
                       batch_size=batch, n_epochs=hp["n_epochs"], gamma=hp["gamma"],
                       gae_lambda=hp["gae_lambda"], clip_range=hp["clip_range"],
                       ent_coef=hp["ent_coef"], seed=args.seed, device="cpu", verbose=0)


def successive_halving(args, log=print) -> tuple[dict[str, Any], Any, list[dict[str, Any]]]:
    """Successive halving over TUNE_GRID within args.frames; (the winning
    hyperparameters, its model, the rounds' records)."""
    configs = [dict(DEFAULTS, **dict(zip(TUNE_GRID, vals)))
               for vals in itertools.product(*TUNE_GRID.values())]
    rounds = max(1, math.ceil(math.log2(len(configs))))
    per_round = args.frames / rounds
    seeds = eval_seeds(args.game, args.tune_seeds, offset=10_000)   # apart from the final eval seeds
    alive: list[dict[str, Any]] = [{"hp": hp, "model": None, "venv": None} for hp in configs]
    history: list[dict[str, Any]] = []
    for rnd in range(rounds):
        steps = max(1, int(per_round / len(alive) / args.frame_skip))
        for c in alive:
            if c["model"] is None:
                c["venv"] = _venv(args)
                c["model"] = _model(argparse.Namespace(**{**vars(args), "load": None}), c["venv"], c["hp"])
            c["model"].learn(total_timesteps=steps, reset_num_timesteps=False)
            c["score"] = evaluate(c["model"], args.game, seeds, args.eval_frames, args.frame_skip)["mean"]
            history.append({"round": rnd, "frames": int(c["model"].num_timesteps * args.frame_skip),
                            "score": c["score"], **{k: c["hp"][k] for k in TUNE_GRID}})
            log(f"tune round {rnd}: {json.dumps(history[-1])}")
        alive.sort(key=lambda c: -c["score"])
        keep = max(1, len(alive) // 2)
        for c in alive[keep:]:
            c["venv"].close()
        alive = alive[:keep]
    best = alive[0]
    best["venv"].close()
    return best["hp"], best["model"], history


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    args.frames = float(args.frames)
    args.eval_every = float(args.eval_every) if args.eval_every else max(args.frames / 5, 1.0)
    try:
        import torch
        from sb3_contrib import MaskablePPO  # noqa: F401
    except ImportError as exc:
        print(f"error: ppo needs the rl extra (pip install 'beyond-grid[rl]'): {exc}", file=sys.stderr)
        return 2
    if args.tune and args.load:
        print("error: --tune trains fresh models: it cannot start from --load", file=sys.stderr)
        return 2
    if args.frames < 1:
        print(f"error: --frames must be at least 1, got {args.frames:g}", file=sys.stderr)
        return 2
    if args.envs < 1:
        print(f"error: --envs must be at least 1, got {args.envs}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    from beyond_grid.envs.core import get_game
    from beyond_grid.registry import UnknownGame
    try:
        args.game = get_game(args.game).spec.name
    except UnknownGame as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: --out {out}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    hp = dict(DEFAULTS)
    for k, v in (("learning_rate", args.lr), ("n_steps", args.n_steps), ("ent_coef", args.ent_coef)):
        if v is not None:
            hp[k] = v
    curve: list[dict[str, Any]] = []
    tuning: list[dict[str, Any]] = []
    model: Any
    t0 = time.time()
    if args.tune:
        hp, model, tuning = successive_halving(args, log=lambda s: print(s, file=sys.stderr))
        model.set_env(_venv(args))
        _record(model, args, curve)
    else:
        venv = _venv(args)
        model = _model(args, venv, hp)
        steps = int(args.frames / args.frame_skip)
        done0 = model.num_timesteps
        _record(model, args, curve)                     # the curve starts at the untrained policy
        if steps > 0:
            model.learn(total_timesteps=steps, callback=_callbacks(args, steps, curve, done0),
                        reset_num_timesteps=False)
        if not curve or curve[-1]["frames"] != int(model.num_timesteps * args.frame_skip):
            _record(model, args, curve)
    model.save(out / "model.zip")
    model.get_env().close()
    wall = time.time() - t0
    trained = int(model.num_timesteps * args.frame_skip)
    result = {"game": args.game, "frames": trained, "wall_s": round(wall, 1),
              "frames_per_s": round(trained / wall, 1) if wall > 0 else None,
              "hyperparameters": {k: hp[k] for k in DEFAULTS}, "tuned": bool(args.tune),
              "eval_seeds": args.eval_seeds, "final": curve[-1], "curve": curve, "tuning": tuning,
              "model": str(out / "model.zip")}
    (out / "result.json").write_text(json.dumps(result, indent=1))
    print(json.dumps({k: result[k] for k in ("game", "frames", "wall_s", "final", "model")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
