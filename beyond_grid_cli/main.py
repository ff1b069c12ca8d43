"""`beyond-grid` (`python -m beyond_grid_cli`): the command line, on top of
every package (dsl <- beyond_grid <- synth <- this); it hands the search the
engine as a game factory (`beyond_grid.engines.game_from_source`).

    beyond-grid games
    beyond-grid describe GAME [--json]
    beyond-grid play GAME --policy PROGRAM [--seeds N | --seed-list S,S] [--json] [--trace FILE.jsonl]
    beyond-grid render GAME --policy PROGRAM --seed S -o out.gif|out.mp4|out.png
    beyond-grid search GAME [--minutes M] [--workers W] [--max-size S] [--backend local|ray]
                            [--address ADDR] [--out DIR] [--resume | --overwrite]
    beyond-grid sketch GAME SKETCH [--max-size N] [--antipattern P ...] [--minutes M] [--workers W]
                            [--out DIR] [--seeds N] [--resume | --overwrite]
    beyond-grid tool        (JSON-RPC 2.0 on stdin/stdout; docs/agent.md)
    beyond-grid mcp         (the same methods as an MCP server over stdio)
    beyond-grid agent GAME --mode sketching|coding --model M --base-url URL [--minutes 20] [--out DIR]
    beyond-grid agent GAME --mode sketching|coding --agent codex|claude [--minutes 20] [--out DIR]
    beyond-grid agent --report DIR [DIR ...]

GAME is a game's name (case-insensitive) or a path to a spec file; PROGRAM is
program text, `@file`, or `original`, `reference`, `trivial` (the spec's
own policies: the original game file's, ours, the do-nothing baseline).
Any bad input prints one line on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from beyond_grid.engines import DEFAULT_ENGINE, ENGINES
from beyond_grid.spec import repeated_seed
from beyond_grid.specio import SpecError
from dsl import DslError
from dsl.__main__ import read_program
from synth.runs import RunError, checkpoint_to_resume, open_recorder, run_to_end

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130    # the shell's code for a program ended by SIGINT
COUNTS_MAX_SIZE = 16


class CliError(Exception):
    """A problem with the user's input, reported in one line."""


POLICY_HELP = ("program text, @file, or one of the spec's own: 'original' (the original game file's active "
               "policy), 'original:2', 'original:3', ... (its commented-out alternatives), 'reference', 'trivial'")


def _game(name: str, engine: str = DEFAULT_ENGINE):
    from beyond_grid.engines import load_game
    return load_game(name, engine=engine)


def _factory(args):
    """The search workers' game factory for --engine."""
    from beyond_grid.engines import engine_factory
    return engine_factory(args.engine)


def _engine_option(p) -> None:
    p.add_argument("--engine", choices=ENGINES, default=DEFAULT_ENGINE,
                   help=f"native (numba, the default) or pybullet (the readable reference); "
                        f"the same scores bit for bit (default {DEFAULT_ENGINE})")


def _policy_text(game, arg: str) -> tuple[str, str]:
    text = game.spec.named_policy(arg)      # SpecError (exit 2) for original:N beyond the file's
    if text is not None:
        return text, f"{game.spec.file}: {arg}"
    return read_program(arg)


def _seed_list(game, n: int | None, seeds: str | None) -> list[int]:
    if seeds is not None:
        try:
            out = [int(s) for s in seeds.split(",") if s.strip()]
        except ValueError:
            raise CliError(f"--seed-list: expected comma-separated integers, got '{seeds}'") from None
        if not out:
            raise CliError("--seed-list is empty")
        twice = repeated_seed(out)
        if twice is not None:
            raise CliError(f"--seed-list: seed {twice} is given more than once (it would count twice)")
        return out
    try:
        return game.spec.first_seeds(n)
    except ValueError as exc:
        hint = " (--seed-list names any others)" if n and n > 1 else ""
        raise CliError(f"--seeds {exc}{hint}") from None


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


def cmd_games(args) -> int:
    from beyond_grid.registry import game_files, load_game_spec
    for name, path in game_files().items():
        spec = load_game_spec(str(path))
        print(f"{name:18s} {spec.summary}" if args.long else name)
    return 0


def cmd_describe(args) -> int:
    from beyond_grid.describe import describe, describe_json
    from beyond_grid.registry import load_game_spec
    spec = load_game_spec(args.game)
    if args.json:
        print(json.dumps(describe_json(spec)))
    else:
        print(describe(spec), end="")
    return 0


def cmd_play(args) -> int:
    game = _game(args.game, args.engine)
    text, origin = _policy_text(game, args.policy)
    policy = game.compile(text, origin=origin)
    seeds = _seed_list(game, args.seeds, args.seed_list)
    scores = []
    from tqdm import tqdm
    trace_file = None
    if args.trace:
        _check_writable(args.trace)
        try:
            trace_file = open(args.trace, "w", encoding="utf-8")  # noqa: SIM115 (closed after the episode)
        except OSError as exc:
            raise CliError(f"--trace {args.trace}: cannot write: {exc.strerror}") from None
    try:
        for s in tqdm(seeds, desc=f"{game.spec.name}", unit="seed", disable=args.json or not sys.stderr.isatty(),
                      file=sys.stderr, leave=False):
            if trace_file is None:
                scores.append(game.play(policy, s))
                continue

            def write(rec, seed=s):
                trace_file.write(json.dumps({"seed": seed, **rec}) + "\n")
            scores.append(game.episode(s, policy, trace=write).run())
    finally:
        if trace_file is not None:
            trace_file.close()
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
    from pathlib import Path

    from beyond_grid.render import check_output, record
    from beyond_grid_apps.replay import ReplayError, describe, search_result, write_replay
    out = args.output
    html = Path(out).suffix.lower() in (".html", ".htm")
    worst = None
    if args.from_dir is not None:
        if args.policy is not None:
            raise CliError("give --policy or --from, not both (--from replays the search's best.dsl)")
        try:
            found = search_result(args.from_dir)
        except ReplayError as exc:
            raise CliError(str(exc)) from None
        name = args.game or found["game"]
        if name is None:
            raise CliError(f"--from {args.from_dir}: summary.json names no game; give GAME")
        game = _game(name, args.engine)
        if found["game"] and found["game"].lower() != game.spec.name.lower():
            raise CliError(f"--from {args.from_dir}: the search was on {found['game']}, not {game.spec.name}")
        text, origin = found["program"], str(Path(args.from_dir) / "best.dsl")
        worst = found
    else:
        if args.game is None or args.policy is None:
            raise CliError("render needs GAME and --policy PROGRAM (or --from a search's output folder)")
        game = _game(args.game, args.engine)
        text, origin = _policy_text(game, args.policy)
    policy = game.compile(text, origin=origin)
    if not html:
        try:
            check_output(out)
        except ValueError as exc:
            if Path(out).suffix.lower() not in (".gif", ".mp4", ".png"):
                raise CliError(f"-o {out}: the output must end in .gif, .mp4 or .png (a picture) "
                               "or .html (a replay)") from None
            raise CliError(f"-o {exc}") from None
    if args.every < 1:
        raise CliError(f"--every must be at least 1, got {args.every}")
    if args.frame is not None and args.frame < 1:
        raise CliError(f"--frame must be at least 1, got {args.frame}")
    if args.seed is not None and args.seed_list is not None:
        raise CliError("give --seed or --seed-list, not both")
    if html and args.frame is not None:
        raise CliError("--frame is for pictures; a .html replay holds every frame")
    if args.seed_list is not None:
        if not html:
            raise CliError("--seed-list needs a .html output (one replay page, a seed menu)")
        seeds = _seed_list(game, None, args.seed_list)
    elif args.seed is not None:
        seeds = [args.seed]
    elif worst is not None:
        seeds = [worst["seed"]]
    else:
        seeds = [game.spec.seeds[0]]
    _check_writable(out)
    if worst is not None:
        print(f"{origin}: {text}  (replaying seed {seeds[0]}; its worst seed is {worst['seed']}, "
              f"score {worst['score']:g})", file=sys.stderr)
    progress = _Progress(f"render {game.spec.name}", game.spec.frames * len(seeds), sys.stderr.isatty())
    try:
        if html:
            seen = {"base": 0, "last": 0}

            def step(frame, total):         # frames over every seed's rollout
                if frame < seen["last"]:
                    seen["base"] += seen["last"]
                seen["last"] = frame
                progress(seen["base"] + frame, total)
            info = write_replay(game, policy, seeds, out, progress=step)
            print(describe(info))
            return 0
        info = record(game, policy, seeds[0], out, every=args.every, frame=args.frame, progress=progress)
    except ReplayError as exc:
        raise CliError(f"-o {out}: {exc}") from None
    except OSError as exc:
        raise CliError(f"-o {out}: cannot write: {exc.strerror}") from None
    finally:
        progress.close()
    print(f"wrote {info['file']}  (seed {info['seed']}, score {info['score']:g}, {info['frames']} frames)")
    return 0


def _search_config(args):
    import os

    from synth.antipatterns import NAMES
    from synth.matcher import PATTERNS
    from synth.search import SearchConfig
    unknown = [n for n in args.no_antipattern if n not in NAMES and n != PATTERNS]
    if unknown:
        raise CliError(f"--no-antipattern: unknown antipattern '{unknown[0]}' "
                       f"(beyond-grid search GAME --list-antipatterns lists them)")
    if args.min_size is not None and args.max_size is not None and args.min_size > args.max_size:
        raise CliError(f"--min-size {args.min_size} is above --max-size {args.max_size}: nothing to search")
    if args.address is not None and args.backend != "ray":
        raise CliError("--address needs --backend ray")
    if args.snapshot_every <= 0:
        raise CliError(f"--snapshot-every must be positive, got {args.snapshot_every}")
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    minutes = args.minutes
    if minutes is None and args.max_size is None:
        minutes = 20.0          # the paper's budget per game
    if args.backend == "ray" and workers < 1:
        raise CliError("--backend ray needs at least one worker")
    cfg = SearchConfig(minutes=minutes, max_size=args.max_size, min_size=args.min_size, workers=workers,
                       backend=args.backend, address=args.address, seeds=args.seeds,
                       seed_order=args.seed_order, disabled=tuple(args.no_antipattern),
                       antipatterns=not args.no_antipatterns, ours=not args.no_ours,
                       baseline=not args.no_baseline, heldout=not args.no_heldout,
                       snapshot_every=args.snapshot_every,
                       memo_mb=0.0 if getattr(args, "no_memo", False) else getattr(args, "memo_mb", 2048.0))
    try:
        cfg.check()
    except ValueError as exc:
        raise CliError(str(exc)) from None
    return cfg


def _list_antipatterns() -> int:
    from synth.antipatterns import ANTIPATTERNS
    for p in ANTIPATTERNS:
        fixed = "" if p.switchable else ", always on"
        print(f"{p.name:28s} {p.origin}{fixed}: {p.reason}")
    return 0


def _print_counts(spec, max_size: int, cfg) -> int:
    from synth.counts import counts
    table = counts(spec, max_size, cfg.disabled, ours=cfg.ours, antipatterns=cfg.antipatterns)
    print(f"{spec.name}: per size, without antipatterns / kept with them")
    print(f"{'size':>4} {'all':>14} {'kept':>9} {'actions':>14} {'kept':>8} {'candidates':>14} {'kept':>8}")
    for r in table["rows"]:
        print(f"{r['size']:4d} {r['all']:14d} {r['all_kept']:9d} {r['actions']:14d} "
              f"{r['actions_kept']:8d} {r['candidates']:14d} {r['candidates_kept']:8d}")
    print(f"pruned {table['pruned']}:", ", ".join(f"{k} {v}" for k, v in
                                                 sorted(table["pruned_by"].items(), key=lambda kv: -kv[1]) if v))
    return 0


def _report(game, recorder, result, no_pictures: bool, headline: str, best_line) -> int:
    """A finished search's (or auto sketch's) files and its summary on stdout."""
    def draw(program, path):
        from beyond_grid.render import record
        record(game, game.compile(program), game.spec.seeds[0], path)
    files = recorder.finish(result, draw, picture=not no_pictures)
    print(headline)
    b = result.best
    base = result.baseline
    if base is not None and (b is None or (b.source != "baseline" and base.score > b.score)):
        # a baseline longer than the size bound is scored but, as in the original, is never the best
        print(f"(the game file's own policy, size {base.size}, scored min {base.score:g}: it is longer "
              f"than the size bound, so it is not a candidate; docs/search.md, section 5)")
    if b is None:
        print("no candidate was scored")
    else:
        ev = result.eval or {}
        print(best_line(b))
        print(f"  search seeds   min {ev['min']:g}  mean {ev['mean']:.2f}  over {len(ev['seeds'])}")
        if result.heldout:
            h = result.heldout
            print(f"  held-out seeds min {h['min']:g}  mean {h['mean']:.2f}  over {len(h['seeds'])}")
    print("wrote " + ", ".join(files))
    return _status(result)


def _status(result) -> int:
    """0, or 130 (the shell's code for SIGINT) for a search ended by Ctrl-C:
    its files are written, but a script can tell it from a finished one."""
    return EXIT_INTERRUPTED if result.stopped == "interrupted" else 0


def _seed_count(game, n: int | None) -> None:
    """--seeds of a search or sketch, checked before anything is written
    (the search checks it again when it starts)."""
    from synth.search import check_seed_count
    try:
        check_seed_count(game.spec, n)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def cmd_search(args) -> int:
    if args.list_antipatterns:
        return _list_antipatterns()
    if not args.game:
        raise CliError("search needs a GAME (beyond-grid games lists them)")
    game = _game(args.game, args.engine)
    cfg = _search_config(args)
    if args.counts:
        size = args.max_size or 8
        if size > COUNTS_MAX_SIZE:
            raise CliError(f"--counts builds every expression up to --max-size; "
                           f"at most {COUNTS_MAX_SIZE} (the kept expressions are built), got {size}")
        return _print_counts(game.spec, size, cfg)
    from synth.search import Search
    out = args.out or f"out/search/{game.spec.name.lower()}"
    _seed_count(game, args.seeds)
    state = checkpoint_to_resume(out, resume=args.resume, overwrite=args.overwrite)
    recorder = open_recorder(out, resumed=state is not None, quiet=args.quiet)
    try:
        run = Search(game.spec, cfg, recorder, _factory(args), checkpoint=recorder.checkpoint, resume=state)
    except ValueError as exc:       # a checkpoint of another search (ResumeError) too
        raise CliError(str(exc)) from None
    budget = f"{cfg.minutes:g} min" if cfg.minutes else "no time limit"
    bound = f", sizes up to {cfg.max_size}" if cfg.max_size else ""
    if not args.quiet:
        how = "resuming" if state is not None else "searching"
        print(f"{how} {game.spec.name}: {budget}{bound}, {cfg.workers} worker(s) ({cfg.backend}), "
              f"writing {out}/ (Ctrl-C ends it cleanly; --resume goes on)", file=sys.stderr)
    result = run_to_end(run)
    c = result.counters
    rpt = f"{c['rollouts'] / c['tested']:.2f}" if c["tested"] else "-"
    return _report(game, recorder, result, args.no_pictures,
                   f"{game.spec.name}: stopped ({result.stopped}) after {result.elapsed:.1f}s; "
                   f"tested {c['tested']} candidates, {c['rollouts']} rollouts ({rpt} per test)",
                   lambda b: f"best (size {b.size}): {b.program}")


def cmd_sketch(args) -> int:
    """A sketch search (synth.sketch): the best completed policy per fragment size."""
    from synth.search import SearchConfig
    from synth.sketch import SketchError, sketch_search
    if args.auto:
        return _cmd_autosketch(args)
    if args.sketch is None:
        raise CliError("sketch: give a SKETCH (program text with a HOLE, or @file), or --auto")
    given = [opt for dest, (opt, default) in args.auto_only.items() if getattr(args, dest) != default]
    if given:
        raise CliError(f"sketch: {given[0]} is an --auto option (this sketch search would ignore it)")
    game = _game(args.game, args.engine)
    text, _ = read_program(args.sketch)
    workers = 0 if args.workers is None else args.workers
    cfg = SearchConfig(minutes=args.minutes, max_size=args.max_size, workers=workers, seeds=args.seeds,
                       snapshot_every=args.snapshot_every)
    out = args.out or f"out/sketch/{game.spec.name.lower()}"
    _seed_count(game, args.seeds)
    state = checkpoint_to_resume(out, resume=args.resume, overwrite=args.overwrite)
    try:
        cfg.check()
        run = sketch_search(game.spec, text, cfg, tuple(args.antipattern), None, _factory(args),
                           checkpoint=f"{out}/state.json", resume=state)
    except (SketchError, ValueError) as exc:      # a checkpoint of another search (ResumeError) too
        raise CliError(str(exc)) from None
    # the recorder (which starts the history afresh) only once the sketch is known to be good
    recorder = open_recorder(out, resumed=state is not None, quiet=args.quiet)
    run.on_record = recorder
    result = run_to_end(run)
    files = recorder.finish(result, None, picture=False)
    print(f"{game.spec.name}: sketch {result.sketch} (hole: {result.hole}"
          f"{', may use #0' if result.binder else ''}); stopped ({result.stopped}) after "
          f"{result.elapsed:.1f}s; tested {result.tested} fragments")
    print(f"Best policies of each hole size up to {result.max_size}:")
    for row in result.by_size:
        print(f"{row['size']:3d}  score {row['score']:g}  {row['policy']}  "
              f"HOLE = {row['fragment']} (size {row['fragment_size']})")
    print("wrote " + ", ".join(files))
    return _status(result)


def _cmd_autosketch(args) -> int:
    """`sketch GAME --auto`: sketches punched into the best programs so far,
    each hole searched bottom-up, one budget (synth.autosketch)."""
    from synth.autosketch import DEFAULT_HOLE_SIZES, AutoConfig, auto_sketch_search
    from synth.search import SearchConfig
    if args.sketch is not None:
        raise CliError(f"sketch --auto makes its own sketches; drop the SKETCH argument ({args.sketch!r})")
    for opt in ("resume", "antipattern"):
        if getattr(args, opt):
            raise CliError(f"sketch --auto: --{opt} is not supported")
    game = _game(args.game, args.engine)
    try:
        sizes = tuple(int(x) for x in args.hole_sizes.split(",") if x.strip()) if args.hole_sizes else None
    except ValueError:
        raise CliError(f"--hole-sizes: expected comma-separated sizes, got '{args.hole_sizes}'") from None
    if sizes is None:
        top = args.max_size or DEFAULT_HOLE_SIZES[-1]
        sizes = tuple(h for h in DEFAULT_HOLE_SIZES if h < top) + (top,)
    minutes = args.minutes
    if minutes is None and args.max_sketches is None:
        minutes = 20.0
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    # --max-size bounds both what the plain phase enumerates and the largest fragment
    cfg = SearchConfig(minutes=minutes, workers=workers, seeds=args.seeds, heldout=not args.no_heldout,
                       snapshot_every=args.snapshot_every, max_size=args.max_size)
    auto = AutoConfig(plain_fraction=args.plain_fraction, plain_candidates=args.plain_candidates,
                      hole_sizes=sizes, sketch_candidates=args.sketch_candidates,
                      sketch_seconds=args.sketch_seconds, max_sketches=args.max_sketches,
                      parents=args.parents, reference=not args.no_reference)
    out = args.out or f"out/autosketch/{game.spec.name.lower()}"
    _seed_count(game, args.seeds)
    checkpoint_to_resume(out, overwrite=args.overwrite, resumable=False)
    try:
        cfg.check()
        run = auto_sketch_search(game.spec, cfg, auto, None, _factory(args))
    except ValueError as exc:
        raise CliError(str(exc)) from None
    recorder = open_recorder(out, resumable=False, quiet=args.quiet)   # an auto sketch keeps no checkpoint

    def on_record(rec):
        recorder(rec)
        if args.quiet:
            return
        if rec["event"] == "sketch":
            best = "-" if rec["best_score"] is None else format(rec["best_score"], "g")
            print(f"[{rec['elapsed']:7.1f}s] tested {rec['tested']:6d}  best {best}  "
                  f"sketch {rec['n']} (hole {rec['hole']}, up to {rec['bound']}): {rec['sketch']}",
                  file=sys.stderr, flush=True)
        elif rec["event"] == "phase":
            print(f"[{rec['elapsed']:7.1f}s] plain search done ({rec['plain_candidates']} candidates); "
                  "sketching", file=sys.stderr, flush=True)
    run.on_record = on_record
    if not args.quiet:
        budget = f"{minutes:g} min" if minutes else "no time limit"
        print(f"auto sketching {game.spec.name}: {budget}, hole sizes {', '.join(map(str, sizes))}, "
              f"{workers} worker(s), writing {out}/ (Ctrl-C ends it cleanly)", file=sys.stderr)
    result = run_to_end(run)
    return _report(game, recorder, result, args.no_pictures,
                   f"{game.spec.name}: auto sketch stopped ({result.stopped}) after {result.elapsed:.1f}s; "
                   f"tested {result.tested} candidates ({result.plain_tested} in the plain search), "
                   f"{len(result.sketches)} sketches",
                   lambda b: f"best (size {b.size}, from {b.source}): {b.program}")


def cmd_tool(args) -> int:
    """JSON-RPC 2.0 over stdin/stdout, one request a line (docs/agent.md)."""
    from agent_tools.tool import Tool, serve
    return serve(tool=Tool(args.engine))


def cmd_mcp(args) -> int:
    """The tool's methods as an MCP server over stdio (docs/agent.md section 3)."""
    try:
        import mcp.server.fastmcp  # noqa: F401

        from agent_tools.mcp_server import serve
        from agent_tools.tool import Tool
    except ImportError as exc:
        raise CliError(f"beyond-grid mcp needs the agents extra (pip install 'beyond-grid[agents]'): {exc}") from None
    return serve(tool=Tool(args.engine))


def cmd_agent(args) -> int:
    """An LLM agent on a game (agentic sketching, or the coding-agent baseline): a chat model at an
    OpenAI-compatible endpoint, or a CLI coding agent (Codex, Claude Code) over MCP; or --report DIR."""
    if args.report is not None:
        from agent_tools.accounting import AccountingError, format_table, tool_call_table
        try:
            tables = [tool_call_table(d) for d in args.report]
        except AccountingError as exc:
            raise CliError(str(exc)) from None
        print(format_table(tables))
        return 0
    if args.game is None:
        raise CliError("agent: give a GAME (or --report DIR)")
    if args.agent in ("codex", "claude"):
        try:
            import mcp.server.fastmcp  # noqa: F401
        except ImportError as exc:
            raise CliError(f"beyond-grid agent --agent {args.agent} needs the agents extra "
                           f"(pip install 'beyond-grid[agents]'): {exc}") from None
        from agent_tools.cli_agents import run_cli_agent
        from agent_tools.runner import AgentError
        try:
            return run_cli_agent(args)
        except AgentError as exc:
            raise CliError(str(exc)) from None
    for opt in ("model", "base_url"):
        if getattr(args, opt) is None:
            raise CliError(f"agent --agent openai needs --{opt.replace('_', '-')}")
    try:
        import openai  # noqa: F401
    except ImportError as exc:
        raise CliError(f"beyond-grid agent needs the agents extra (pip install 'beyond-grid[agents]'): {exc}") from None
    from agent_tools.runner import AgentError, run_agent
    try:
        return run_agent(args)
    except AgentError as exc:
        raise CliError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="beyond-grid", description="Programmatic policies for continuous games.")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    p = sub.add_parser("games", help="list the games, one a line")
    p.add_argument("--long", action="store_true", help="add each game's one-line summary")
    p.set_defaults(fn=cmd_games)

    p = sub.add_parser("describe", help="a game's rules, reward, sensors, templates and seeds")
    p.add_argument("game", help="game name or spec file")
    p.add_argument("--json", action="store_true", help="one JSON object: arena, frames, seeds, templates, "
                                                        "sensors, functions")
    p.set_defaults(fn=cmd_describe)

    p = sub.add_parser("play", help="score a policy on a game's evaluation seeds")
    p.add_argument("game", help="game name or spec file")
    p.add_argument("--policy", required=True, help=POLICY_HELP)
    p.add_argument("--seeds", type=int, default=None, help="use the first N evaluation seeds (default: all)")
    p.add_argument("--seed-list", default=None, help="explicit comma-separated seeds instead")
    p.add_argument("--json", action="store_true", help="print one JSON object (scores, min, mean)")
    p.add_argument("--trace", default=None, metavar="FILE.jsonl",
                   help="write every frame (objects, actions, reward, events) as one JSON line")
    _engine_option(p)
    p.set_defaults(fn=cmd_play)

    p = sub.add_parser("render", help="a top-down animation, picture or interactive HTML replay of a rollout")
    p.add_argument("game", nargs="?", help="game name or spec file (with --from: default the search's)")
    p.add_argument("--policy", default=None, help=POLICY_HELP)
    p.add_argument("--from", dest="from_dir", default=None, metavar="DIR",
                   help="a search's output folder: its best.dsl, on its worst seed (summary.json) unless --seed")
    p.add_argument("--seed", type=int, default=None, help="level seed (default: the first evaluation seed)")
    p.add_argument("--seed-list", default=None, help="replay.html: several comma-separated seeds in one page")
    p.add_argument("-o", "--output", required=True,
                   help="replay.html (interactive: the program with the branch taken at each frame), "
                        "out.gif, out.mp4 (needs the viz extra) or out.png")
    p.add_argument("--every", type=int, default=3, help="animation: one picture every N frames (default 3)")
    p.add_argument("--frame", type=int, default=None, help="stop at this frame (a .png shows the episode up to it)")
    _engine_option(p)
    p.set_defaults(fn=cmd_render)

    p = sub.add_parser("search", help="bottom-up policy search (docs/search.md)",
                       description="Enumerate programs by size, prune them with antipatterns, score "
                                   "each by the minimum over the game's seeds, keep the best.")
    p.add_argument("game", nargs="?", help="game name or spec file")
    p.add_argument("--minutes", type=float, default=None,
                   help="time budget (default 20, the paper's; none with --max-size alone)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: one per core; 0: evaluate in this process)")
    p.add_argument("--max-size", type=int, default=None,
                   help="largest expression size to enumerate (default: the game's max_length)")
    p.add_argument("--min-size", type=int, default=None,
                   help="smallest candidate size scored (default: the game's min_length, usually 1)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: forked processes; ray: Ray actors (the 'cluster' extra)")
    p.add_argument("--address", default=None, help="with --backend ray: an existing cluster's address")
    p.add_argument("--memo-mb", type=float, default=2048.0,
                   help="behavioural memo per worker, MiB (default 2048; scores are the same with or without)")
    p.add_argument("--no-memo", action="store_true",
                   help="score every candidate by a plain rollout (the same results, slower)")
    p.add_argument("--out", default=None, help="output directory (default out/search/GAME)")
    p.add_argument("--resume", action="store_true",
                   help="go on from the interrupted (or killed) search in --out (its state.json); "
                        "give the same options; --minutes is this run's budget")
    p.add_argument("--overwrite", action="store_true",
                   help="start afresh even where --out holds an earlier search's state.json "
                        "(without it, or --resume, that is refused)")
    p.add_argument("--seeds", type=int, default=None, help="use the first N evaluation seeds (default: all)")
    p.add_argument("--seed-order", choices=("learned", "fixed"), default="learned",
                   help="run each candidate's seeds hardest first (learned) or in order")
    p.add_argument("--no-antipattern", action="append", default=[], metavar="NAME",
                   help="switch one antipattern off (repeatable)")
    p.add_argument("--no-antipatterns", action="store_true", help="switch every antipattern off")
    p.add_argument("--list-antipatterns", action="store_true", help="list the antipatterns and exit")
    p.add_argument("--counts", action="store_true",
                   help="print expressions per size with and without antipatterns (to --max-size, "
                        "default 8) and exit")
    p.add_argument("--no-ours", action="store_true",
                   help="switch the project's own antipatterns off (the original's space exactly)")
    p.add_argument("--no-baseline", action="store_true",
                   help="do not score the game's own policy first")
    p.add_argument("--no-heldout", action="store_true", help="skip scoring the best on held-out seeds")
    p.add_argument("--no-pictures", action="store_true", help="skip best.png (progress.png is still drawn)")
    p.add_argument("--snapshot-every", type=float, default=10.0,
                   help="seconds between progress lines and snapshot records (default 10)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    _engine_option(p)
    p.set_defaults(fn=cmd_search)

    p = sub.add_parser("sketch", help="sketch search: fill a program's holes (docs/agent.md)",
                       description="Enumerate fragments for the sketch's hole (HOLE, HOLE:type or SUB; "
                                   "every occurrence gets the same fragment), score each completed "
                                   "policy, print the best per fragment size.")
    p.add_argument("game", help="game name or spec file")
    p.add_argument("sketch", nargs="?", help="the sketch: program text with holes, or @file (none with --auto)")
    p.add_argument("--auto", action="store_true",
                   help="no sketch given: punch holes into the best programs found so far and search each "
                        "(after a short plain search), under one budget (docs/agent.md section 5)")
    p.add_argument("--max-size", type=int, default=None,
                   help="largest fragment size (default 10; with --auto: 8, the last of --hole-sizes, and "
                        "also the plain phase's bound, default the game's)")
    p.add_argument("--antipattern", action="append", default=[], metavar="P",
                   help="a pattern (DSL text, may use #0) no fragment may contain (repeatable)")
    p.add_argument("--minutes", type=float, default=None,
                   help="time budget (default: until done; with --auto: 20, or none with --max-sketches)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default 0: in this process; with --auto: one per core)")
    p.add_argument("--seeds", type=int, default=None, help="use the first N evaluation seeds (default: all)")
    p.add_argument("--out", default=None,
                   help="output directory (default out/sketch/GAME; with --auto: out/autosketch/GAME)")
    p.add_argument("--resume", action="store_true",
                   help="go on from the interrupted (or killed) sketch search in --out (its state.json); "
                        "give the same sketch and options; --minutes is this run's budget")
    p.add_argument("--overwrite", action="store_true",
                   help="start afresh even where --out holds an earlier sketch search's state.json "
                        "(without it, or --resume, that is refused)")
    p.add_argument("--snapshot-every", type=float, default=10.0, help="seconds between progress lines")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    a = p.add_argument_group("--auto")
    a.add_argument("--max-sketches", type=int, default=None, help="stop after this many sketches")
    a.add_argument("--plain-fraction", type=float, default=0.25,
                   help="share of the budget for the opening plain search (default 0.25)")
    a.add_argument("--plain-candidates", type=int, default=None,
                   help="end the plain search after this many candidates instead (deterministic)")
    a.add_argument("--hole-sizes", default=None, help="fragment bounds in turn, as 4,6,8 (default up to --max-size)")
    a.add_argument("--sketch-candidates", type=int, default=None,
                   help="most completions per sketch (default: a time slice, 5%% of the budget)")
    a.add_argument("--sketch-seconds", type=float, default=None, help="time slice per sketch")
    a.add_argument("--parents", type=int, default=4, help="how many of the best programs get holes (default 4)")
    a.add_argument("--no-reference", action="store_true", help="do not score the game's reference policy first")
    a.add_argument("--no-heldout", action="store_true", help="skip scoring the best on held-out seeds")
    a.add_argument("--no-pictures", action="store_true", help="skip best.png")
    # what a sketch without --auto must leave alone (it would be ignored there; skipping the
    # held-out scores or the picture it never makes is harmless)
    _engine_option(p)
    p.set_defaults(fn=cmd_sketch, auto_only={x.dest: (x.option_strings[0], x.default) for x in a._group_actions
                                             if x.dest not in ("no_heldout", "no_pictures")})

    p = sub.add_parser("tool", help="JSON-RPC 2.0 tool on stdin/stdout for agents (docs/agent.md)",
                       description="Reads JSON-RPC 2.0 requests, one per line, on stdin and answers each on "
                                   "stdout, until stdin ends. Methods: games, describe, check, evaluate, "
                                   "sketch, render (docs/agent.md section 2; a bad request gets a JSON-RPC "
                                   "error, and the tool goes on).")
    _engine_option(p)
    p.set_defaults(fn=cmd_tool)

    p = sub.add_parser("mcp", help="the tool's methods as an MCP server over stdio (docs/agent.md)",
                       description="The tool's six methods as MCP tools, served over stdio with the official "
                                   "MCP SDK (the agents extra), for an agent such as the Codex CLI or Claude "
                                   "Code (docs/agent.md section 3).")
    _engine_option(p)
    p.set_defaults(fn=cmd_mcp)

    p = sub.add_parser("agent", help="run an LLM agent on a game: agentic sketching or the coding agent",
                       description="A chat model at an OpenAI-compatible endpoint (--agent openai), or the "
                                   "Codex CLI or Claude Code over a per-run MCP server, writes policies; the "
                                   "best the tool scored is kept (docs/agent.md sections 4-7).")
    p.add_argument("game", nargs="?", help="game name or spec file")
    p.add_argument("--mode", choices=("sketching", "sketch", "coding"), default="sketching",
                   help="sketching (or sketch; the default): check, evaluate, sketch, describe; coding "
                        "(the baseline): check, evaluate")
    p.add_argument("--agent", choices=("openai", "codex", "claude"), default="openai",
                   help="openai: a chat-completions loop (--model, --base-url); codex: `codex exec`; "
                        "claude: `claude -p` (default openai)")
    p.add_argument("--model", default=None, help="the model name (needed with --agent openai)")
    p.add_argument("--base-url", default=None, help="--agent openai: the endpoint, as http://127.0.0.1:8000/v1")
    p.add_argument("--api-key", default=None, help="API key (default: $OPENAI_API_KEY; a dummy for local servers)")
    p.add_argument("--minutes", type=float, default=20.0, help="wall-clock budget (default 20, the paper's)")
    p.add_argument("--max-turns", type=int, default=200, help="--agent openai: most model replies (default 200)")
    p.add_argument("--seeds", type=int, default=None,
                   help="score on the first N evaluation seeds (default: all)")
    p.add_argument("--out", default=None, help="output directory (default out/agent/GAME-MODE[-AGENT])")
    p.add_argument("--request-timeout", type=float, default=600.0, help="seconds per model request (default 600)")
    p.add_argument("--agent-command", default=None, metavar="EXE",
                   help="--agent codex|claude: the executable (default: codex or claude on PATH)")
    p.add_argument("--agent-arg", action="append", default=[], metavar="ARG",
                   help="--agent codex|claude: one more argument for its command line (repeatable)")
    p.add_argument("--report", nargs="+", default=None, metavar="DIR",
                   help="print the tool-call table of these session or agent-run folders and exit")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(fn=cmd_agent)

    p = sub.add_parser("ppo", add_help=False, help="MaskablePPO baseline on a game (the rl extra; docs/rl.md)",
                       description="beyond-grid ppo GAME --frames N --envs E [--tune] --out DIR "
                                   "(beyond-grid ppo --help for every option)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["ppo"]:
        # ppo owns its options (argparse's REMAINDER would not pass a leading --help on)
        from beyond_grid_apps.ppo import main as ppo_main
        return ppo_main(argv[1:])
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return args.fn(args)
    except DslError as err:
        print(f"error: {err.one_line()}", file=sys.stderr)
    except (SpecError, CliError, RunError) as err:
        print(f"error: {err}", file=sys.stderr)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader went away (`... | head`): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
