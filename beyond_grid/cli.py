"""`beyond-grid`: the command line.

    beyond-grid games
    beyond-grid describe GAME
    beyond-grid play GAME --policy PROGRAM [--seeds N] [--json]
    beyond-grid render GAME --policy PROGRAM --seed S -o out.gif|out.mp4|out.png

GAME is a game's name (case-insensitive) or a path to a spec file; PROGRAM is
program text, `@file`, `reference` or `trivial` (the spec's own policies).
Any bad input prints one line on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import json
import sys

from dsl import DslError
from dsl.__main__ import read_program
from beyond_grid.level import LevelError
from beyond_grid.specio import SpecError

EXIT_USAGE = 2


class CliError(Exception):
    """A problem with the user's input, reported in one line."""


def _game(name: str):
    from beyond_grid.game import Game
    from beyond_grid.registry import load_game_spec
    return Game(load_game_spec(name))


def _policy_text(game, arg: str) -> tuple[str, str]:
    if arg in ("reference", "trivial"):
        text = getattr(game.spec, arg)
        if text is None:
            raise CliError(f"{game.spec.name} has no {arg} policy in its spec")
        return text, f"{game.spec.file}: {arg}"
    return read_program(arg)


def _seed_list(game, n: int | None, seeds: str | None) -> list[int]:
    if seeds:
        try:
            out = [int(s) for s in seeds.split(",") if s.strip()]
        except ValueError:
            raise CliError(f"--seed-list: expected comma-separated integers, got '{seeds}'") from None
        if not out:
            raise CliError("--seed-list is empty")
        return out
    all_seeds = game.eval_seeds
    if n is None:
        return all_seeds
    if n < 1:
        raise CliError(f"--seeds must be at least 1, got {n}")
    return all_seeds[:n]


class _Progress:
    """Periodic progress lines on stderr for long runs (silent when piped
    with --quiet)."""

    def __init__(self, label: str, total: int, enabled: bool):
        from tqdm import tqdm
        self.bar = tqdm(total=total, desc=label, unit="frame", disable=not enabled, leave=False,
                        file=sys.stderr, mininterval=0.5)
        self.last = 0

    def __call__(self, frame: int, total: int):
        self.bar.update(frame - self.last)
        self.last = frame

    def close(self):
        self.bar.close()


def _check_writable(path: str):
    """Fail before a long run, not after it."""
    import os
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise CliError(f"{path}: cannot write: no directory {parent}")
    if not os.access(parent, os.W_OK):
        raise CliError(f"{path}: cannot write: {parent} is not writable")


def _check_writable(path: str):
    """Fail before a long run, not after it."""
    import os
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise CliError(f"{path}: cannot write: no directory {parent}")
    if not os.access(parent, os.W_OK):
        raise CliError(f"{path}: cannot write: {parent} is not writable")


def cmd_games(args) -> int:
    from beyond_grid.registry import game_files, load_game_spec
    for name, path in game_files().items():
        spec = load_game_spec(str(path))
        print(f"{name:18s} {spec.summary}" if args.long else name)
    return 0


def cmd_describe(args) -> int:
    from beyond_grid.describe import describe
    print(describe(_game(args.game).spec))
    return 0


def cmd_play(args) -> int:
    game = _game(args.game)
    text, origin = _policy_text(game, args.policy)
    policy = game.compile(text, origin=origin)
    seeds = _seed_list(game, args.seeds, args.seed_list)
    scores = []
    from tqdm import tqdm
    for s in tqdm(seeds, desc=f"{game.spec.name}", unit="seed", disable=args.json or not sys.stderr.isatty(),
                  file=sys.stderr, leave=False):
        scores.append(game.play(policy, s))
    result = {"game": game.spec.name, "policy": policy.text, "seeds": seeds, "scores": scores,
              "min": min(scores), "mean": sum(scores) / len(scores)}
    if args.json:
        print(json.dumps(result))
        return 0
    for s, v in zip(seeds, scores):
        print(f"seed {s:4d}  {v:g}")
    print(f"min {result['min']:g}  mean {result['mean']:.2f}  over {len(seeds)} seeds")
    return 0


def cmd_render(args) -> int:
    from beyond_grid.render import record
    game = _game(args.game)
    text, origin = _policy_text(game, args.policy)
    policy = game.compile(text, origin=origin)
    out = args.output
    if not out.lower().endswith((".gif", ".mp4", ".png")):
        raise CliError(f"-o {out}: the output must end in .gif, .mp4 or .png")
    if args.every < 1:
        raise CliError(f"--every must be at least 1, got {args.every}")
    _check_writable(out)
    _check_writable(out)
    progress = _Progress(f"render {game.spec.name}", game.spec.frames, sys.stderr.isatty())
    try:
        info = record(game, policy, args.seed, out, every=args.every, frame=args.frame, progress=progress)
    except OSError as exc:
        raise CliError(f"-o {out}: cannot write: {exc.strerror}") from None
    finally:
        progress.close()
    print(f"wrote {info['file']}  (seed {args.seed}, score {info['score']:g}, {info['frames']} frames)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="beyond-grid", description="Programmatic policies for continuous games.")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    p = sub.add_parser("games", help="list the games, one a line")
    p.add_argument("--long", action="store_true", help="add each game's one-line summary")
    p.set_defaults(fn=cmd_games)

    p = sub.add_parser("describe", help="a game's rules, reward, sensors, templates and seeds")
    p.add_argument("game", help="game name or spec file")
    p.set_defaults(fn=cmd_describe)

    p = sub.add_parser("play", help="score a policy on a game's evaluation seeds")
    p.add_argument("game", help="game name or spec file")
    p.add_argument("--policy", required=True, help="program text, @file, 'reference' or 'trivial'")
    p.add_argument("--seeds", type=int, default=None, help="use the first N evaluation seeds (default: all)")
    p.add_argument("--seed-list", default=None, help="explicit comma-separated seeds instead")
    p.add_argument("--json", action="store_true", help="print one JSON object (scores, min, mean)")
    p.set_defaults(fn=cmd_play)

    p = sub.add_parser("render", help="a top-down animation or picture of one rollout")
    p.add_argument("game", help="game name or spec file")
    p.add_argument("--policy", required=True, help="program text, @file, 'reference' or 'trivial'")
    p.add_argument("--seed", type=int, default=1, help="level seed (default 1)")
    p.add_argument("-o", "--output", required=True, help="out.gif, out.mp4 (needs the viz extra) or out.png")
    p.add_argument("--every", type=int, default=3, help="animation: one picture every N frames (default 3)")
    p.add_argument("--frame", type=int, default=None, help="stop at this frame (a .png shows it)")
    p.set_defaults(fn=cmd_render)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return args.fn(args)
    except DslError as err:
        print(f"error: {err.one_line()}", file=sys.stderr)
    except (SpecError, LevelError, CliError) as err:
        print(f"error: {err}", file=sys.stderr)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
