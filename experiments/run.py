"""Run the paper's experiment grid: every (game, method) cell with its budget.

    python -m experiments.run --games MouseCats,Chase|all --methods search,sketch,agent-sketch,agent-coding,ppo
                              --minutes 20 --workers 16 --out out/experiments

Each cell is one command of the project's CLI, run in a child process, its
outputs and logs in DIR/<game>/<method>/:

* ``search``: ``beyond-grid search GAME --minutes M --workers W --out CELL``
  (summary.json, history.jsonl, best.dsl);
* ``sketch``: ``beyond-grid sketch GAME --auto --minutes M --workers W --out CELL``,
  LLM-free sketching (absent where ``beyond-grid sketch`` has no ``--auto``);
* ``agent-sketch``, ``agent-coding``: ``beyond-grid agent GAME --mode ... --agent
  openai --model MODEL --base-url URL --minutes M --out CELL`` (log.jsonl,
  summary.json), given a model endpoint (``--base-url`` or ``$OPENAI_BASE_URL``,
  ``--model`` or ``$OPENAI_MODEL``); or ``--agent codex|claude`` (the Codex CLI
  or Claude Code on PATH; session/log.jsonl);
* ``ppo``: ``beyond-grid ppo GAME --frames F --out CELL`` (result.json,
  curve.csv), given the ``rl`` extra (torch).

Every game also gets a ``trivial`` cell: ``beyond-grid play GAME --policy
trivial --json``, the zero of the report's normalisation. A cell keeps its
command's stdout and stderr (stdout.txt, stderr.txt) and, once its command
has succeeded, cell.json; a cell with a cell.json is skipped when the run is
started again (resumable), any other cell is run again from scratch. A
method that cannot run here is reported in one line and its cells are
absent (not zero); DIR/run.json records the runs and those reasons.
``--backend ray`` sends the cells to a Ray cluster (``--address``; the
``cluster`` extra), one task per cell, and writes what each sends back.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import importlib.util
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from experiments import paper

METHODS = paper.METHODS
CELL_FILE = "cell.json"
RUN_FILE = "run.json"


class UsageError(Exception):
    """Bad input: the message is printed on one line and the exit status is 2."""


# --- arguments ---------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    def error(self, message: str):              # one line, status 2 (argparse prints the usage too)
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m experiments.run",
                                description="Run each (game, method) cell of the paper's experiments, resumably.")
    p.add_argument("--games", default="all", help="comma-separated game names, or 'all' (default)")
    p.add_argument("--methods", default="search",
                   help=f"comma-separated, of {','.join(METHODS)} (default search)")
    p.add_argument("--minutes", type=float, default=paper.BUDGET_MINUTES,
                   help=f"budget of each program-search cell (default {paper.BUDGET_MINUTES}, the paper's)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes per search/sketch cell (default: one per core; 0: in the cell's process)")
    p.add_argument("--out", default="out/experiments", help="the run's folder (default out/experiments)")
    p.add_argument("--seeds", type=int, default=None, help="score on the first N evaluation seeds (default: all)")
    p.add_argument("--max-size", type=int, default=None,
                   help="search: the largest expression size (default: the game's); sketch: the largest fragment")
    p.add_argument("--heldout", action="store_true", help="search: also score the best on held-out seeds")
    p.add_argument("--pictures", action="store_true", help="search: also draw best.png")
    p.add_argument("--ppo-frames", type=float, default=float(paper.PPO_FRAMES),
                   help="ppo: simulator frames per game (default 1e8, the paper's)")
    p.add_argument("--ppo-envs", type=int, default=8, help="ppo: parallel episodes (default 8)")
    p.add_argument("--ppo-eval-seeds", type=int, default=None, help="ppo: fresh seeds per evaluation")
    p.add_argument("--ppo-tune", action="store_true", help="ppo: successive halving first (the paper's)")
    p.add_argument("--agent", choices=("openai", "codex", "claude"), default="openai",
                   help="agent methods: an OpenAI-compatible endpoint (default), or the Codex CLI or Claude Code "
                        "(the paper's agent was Codex)")
    p.add_argument("--model", default=None, help="agent methods: the model name (default $OPENAI_MODEL)")
    p.add_argument("--base-url", default=None,
                   help="agent methods: an OpenAI-compatible endpoint (default $OPENAI_BASE_URL)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: cells run here, --jobs at a time; ray: one Ray task per cell (the cluster extra)")
    p.add_argument("--address", default=None, help="with --backend ray: the cluster's address (default: a local one)")
    p.add_argument("--jobs", type=int, default=1, help="local backend: cells at a time (default 1)")
    p.add_argument("--quiet", action="store_true", help="only the summary line at the end")
    return p


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = build_parser()
    args = p.parse_args(argv)
    from beyond_grid.registry import game_names
    known = {g.lower(): g for g in game_names()}
    wanted = [g.strip() for g in args.games.split(",") if g.strip()]
    if not wanted:
        raise UsageError("--games: no game given")
    if [w.lower() for w in wanted] == ["all"]:
        args.game_list = [g for g in paper.GAMES if g.lower() in known] + \
            [g for g in game_names() if g not in paper.GAMES]
    else:
        bad = [w for w in wanted if w.lower() not in known]
        if bad:
            raise UsageError(f"--games: unknown game '{bad[0]}' (known: all, {', '.join(game_names())})")
        args.game_list = list(dict.fromkeys(known[w.lower()] for w in wanted))
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise UsageError("--methods: no method given")
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise UsageError(f"--methods: unknown method '{bad[0]}' (known: {', '.join(METHODS)})")
    args.method_list = list(dict.fromkeys(methods))
    if not 0 < args.minutes < float("inf"):
        raise UsageError(f"--minutes: must be a positive number (got {args.minutes:g})")
    for name in ("workers", "seeds", "max_size"):
        v = getattr(args, name)
        lo = 0 if name == "workers" else 1
        if v is not None and v < lo:
            raise UsageError(f"--{name.replace('_', '-')}: must be at least {lo} (got {v})")
    if not 0 <= args.ppo_frames < float("inf"):
        raise UsageError(f"--ppo-frames: must be a number >= 0 (got {args.ppo_frames:g})")
    if args.ppo_envs < 1:
        raise UsageError(f"--ppo-envs: must be at least 1 (got {args.ppo_envs})")
    if args.ppo_eval_seeds is not None and args.ppo_eval_seeds < 1:
        raise UsageError(f"--ppo-eval-seeds: must be at least 1 (got {args.ppo_eval_seeds})")
    if args.jobs < 1:
        raise UsageError(f"--jobs: must be at least 1 (got {args.jobs})")
    if args.address and args.backend != "ray":
        raise UsageError("--address: only with --backend ray")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out} exists and is not a folder")
    return args


# --- what can run here -------------------------------------------------------------------
def cli() -> list[str]:
    return [sys.executable, "-m", "beyond_grid_cli"]


def _help(command: str) -> str:
    r = subprocess.run(cli() + [command, "--help"], capture_output=True, text=True, timeout=120)
    return r.stdout + r.stderr


def agent_mode_names() -> dict[str, str]:
    """The agent command's spelling of the two modes (sketch or sketching; coding)."""
    text = _help("agent")
    m = re.search(r"--mode \{([^}]*)\}", text)
    choices = m.group(1).split(",") if m else []
    sketch = next((c for c in choices if c.startswith("sketch")), "sketch")
    coding = next((c for c in choices if c.startswith("cod")), "coding")
    return {"agent-sketch": sketch, "agent-coding": coding}


def availability(args) -> dict[str, str | None]:
    """For each asked-for method: None if it can run here, else why not (one line)."""
    why: dict[str, str | None] = {}
    for m in args.method_list:
        reason: str | None = None
        if m == "sketch":
            text = _help("sketch")
            if "--auto" not in text:
                reason = ("beyond-grid sketch has no --auto (the LLM-free sketching search is not in this "
                          "checkout)")
            args.sketch_flags = [f for f, keep in (("--no-heldout", args.heldout), ("--no-pictures", args.pictures))
                                 if f in text and not keep]
        elif m in ("agent-sketch", "agent-coding"):
            if args.agent != "openai":
                if shutil.which(args.agent) is None:
                    reason = f"--agent {args.agent}: no '{args.agent}' executable on PATH"
            elif not (args.base_url or os.environ.get("OPENAI_BASE_URL")):
                reason = "needs a model endpoint: give --base-url URL or set OPENAI_BASE_URL"
            elif not (args.model or os.environ.get("OPENAI_MODEL")):
                reason = "needs a model name: give --model NAME or set OPENAI_MODEL"
        elif m == "ppo":
            missing = [mod for mod in ("torch", "stable_baselines3", "sb3_contrib")
                       if importlib.util.find_spec(mod) is None]
            if missing:
                reason = (f"needs the rl extra ({', '.join(missing)} not installed): pip install torch==2.13.0 "
                          "--index-url https://download.pytorch.org/whl/cpu && pip install -e '.[rl]'")
        why[m] = reason
    return why


# --- cells -------------------------------------------------------------------------------
@dataclass
class Cell:
    game: str
    method: str                 # one of METHODS, or "trivial"
    argv_of: list[str] = field(default_factory=list)      # the command with OUT standing for the cell folder
    budget: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return f"{self.game} {self.method}"

    def folder(self, root: Path) -> Path:
        return root / self.game / self.method

    def argv(self, out: str) -> list[str]:
        return [out if a == "{OUT}" else a for a in self.argv_of]


def make_cells(args, available: dict[str, str | None]) -> list[Cell]:
    modes = agent_mode_names() if any(m.startswith("agent-") and available.get(m) is None
                                      for m in args.method_list) else {}
    seeds = ["--seeds", str(args.seeds)] if args.seeds else []
    workers = ["--workers", str(args.workers)] if args.workers is not None else []
    size = ["--max-size", str(args.max_size)] if args.max_size else []
    cells: list[Cell] = []
    for g in args.game_list:
        cells.append(Cell(g, "trivial", ["play", g, "--policy", "trivial", "--json", *seeds],
                          {"seeds": args.seeds}))
        for m in args.method_list:
            if available.get(m) is not None:
                continue
            budget: dict = {"minutes": args.minutes, "seeds": args.seeds}
            if m == "search":
                argv = ["search", g, "--minutes", f"{args.minutes:g}", *workers, "--out", "{OUT}", *seeds, *size]
                argv += [] if args.heldout else ["--no-heldout"]
                argv += [] if args.pictures else ["--no-pictures"]
                budget |= {"workers": args.workers, "max_size": args.max_size}
            elif m == "sketch":
                argv = ["sketch", g, "--auto", "--minutes", f"{args.minutes:g}", *workers, "--out", "{OUT}", *seeds,
                        *size, *getattr(args, "sketch_flags", [])]
                budget |= {"workers": args.workers, "max_size": args.max_size}
            elif m in ("agent-sketch", "agent-coding"):
                model = args.model or os.environ.get("OPENAI_MODEL", "")
                argv = ["agent", g, "--mode", modes[m], "--agent", args.agent]
                if args.agent == "openai":
                    url = args.base_url or os.environ.get("OPENAI_BASE_URL", "")
                    argv += ["--model", model, "--base-url", url]
                    budget |= {"model": model, "base_url": url}
                else:
                    argv += ["--model", model] if model else []
                    budget |= {"agent": args.agent, "model": model or None}
                argv += ["--minutes", f"{args.minutes:g}", "--out", "{OUT}", "--quiet", *seeds]
            else:   # ppo
                argv = ["ppo", g, "--frames", f"{args.ppo_frames:g}", "--envs", str(args.ppo_envs), "--out", "{OUT}",
                        "--quiet"]
                argv += ["--eval-seeds", str(args.ppo_eval_seeds)] if args.ppo_eval_seeds else []
                argv += ["--tune"] if args.ppo_tune else []
                budget = {"frames": args.ppo_frames, "envs": args.ppo_envs, "tune": args.ppo_tune}
            cells.append(Cell(g, m, argv, budget))
    return cells


def read_cell(folder: Path) -> dict | None:
    try:
        data = json.loads((folder / CELL_FILE).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("status") == "done" else None


def _write_json(path: Path, data) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(tmp, path)


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1][:300] if lines else ""


def run_command(argv: list[str], out: Path, cwd: str | None = None) -> tuple[int, float]:
    """Run one cell's command with its output in `out`; stdout and stderr go to
    out/stdout.txt and out/stderr.txt."""
    out.mkdir(parents=True, exist_ok=True)
    t = time.monotonic()
    with open(out / "stdout.txt", "w") as so, open(out / "stderr.txt", "w") as se:
        proc = subprocess.Popen(argv, stdout=so, stderr=se, stdin=subprocess.DEVNULL, cwd=cwd)
        try:
            rc = proc.wait()
        except BaseException:
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise
    return rc, time.monotonic() - t


def _remote_cell(argv_of: list[str]):
    """A cell on a Ray worker: run it in a temporary folder, send its files back."""
    with tempfile.TemporaryDirectory(prefix="bg-cell-") as tmp:
        out = Path(tmp) / "cell"
        argv = [sys.executable, "-m", "beyond_grid_cli"] + [str(out) if a == "{OUT}" else a for a in argv_of]
        rc, wall = run_command(argv, out)
        files = {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    return rc, wall, files


def finish_cell(cell: Cell, folder: Path, rc: int, wall: float, command: str) -> dict:
    """cell.json for a cell whose command succeeded; else why it did not."""
    stdout = (folder / "stdout.txt").read_text(errors="replace") if (folder / "stdout.txt").exists() else ""
    stderr = (folder / "stderr.txt").read_text(errors="replace") if (folder / "stderr.txt").exists() else ""
    info = {"game": cell.game, "method": cell.method, "command": command, "rc": rc, "wall_s": round(wall, 1),
            "budget": cell.budget, "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if rc != 0:
        line = _last_line(stderr) or _last_line(stdout) or f"exit status {rc}"
        unavailable = cell.method.startswith("agent-") and ("model endpoint" in line or "no model" in line)
        return {**info, "status": "unavailable" if unavailable else "failed", "reason": line}
    if cell.method == "trivial":
        try:
            res = json.loads(stdout)
        except ValueError:
            return {**info, "status": "failed", "reason": "play --json printed no JSON"}
        _write_json(folder / "result.json", res)
    elif cell.method == "ppo" and not (folder / "result.json").exists():
        return {**info, "status": "failed", "reason": "no result.json written"}
    elif cell.method != "ppo" and not (folder / "summary.json").exists():
        return {**info, "status": "failed", "reason": "no summary.json written"}
    done = {**info, "status": "done"}
    _write_json(folder / CELL_FILE, done)
    return done


class Progress:
    def __init__(self, total: int, quiet: bool):
        self.total, self.quiet, self.n = total, quiet, 0
        self.lock = threading.Lock()
        self.t0 = time.monotonic()

    def say(self, msg: str, count: bool = False) -> None:
        with self.lock:
            if count:
                self.n += 1
            if not self.quiet:
                print(f"[{time.monotonic() - self.t0:7.0f}s {self.n}/{self.total}] {msg}", file=sys.stderr,
                      flush=True)


def outcome_text(cell: Cell, folder: Path) -> str:
    try:
        if cell.method == "trivial":
            r = json.loads((folder / "result.json").read_text())
            return f"trivial min {r['min']:g}"
        if cell.method == "ppo":
            r = json.loads((folder / "result.json").read_text())
            return f"final min {r['final']['min']:g} mean {r['final']['mean']:g}"
        s = json.loads((folder / "summary.json").read_text())
        best = s.get("best")
        score = best.get("score") if isinstance(best, dict) else s.get("score")
        tests = (s.get("counters") or {}).get("tested", s.get("tests"))
        return f"best {score if score is None else format(score, 'g')}, {tests} tests"
    except (OSError, ValueError, KeyError, TypeError):
        return "done"


def main(argv: list[str] | None = None) -> int:
    try:
        args = parse_args(argv)
        if args.backend == "ray" and importlib.util.find_spec("ray") is None:
            raise UsageError("--backend ray: ray is not installed (pip install -e '.[cluster]')")
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    root = Path(args.out)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: --out: cannot create {root}: {exc.strerror}", file=sys.stderr)
        return 2
    available = availability(args)
    for m, reason in available.items():
        if reason is not None:
            print(f"{m}: not available here, its cells are absent: {reason}", file=sys.stderr)
    cells = make_cells(args, available)
    record_run(root, argv if argv is not None else sys.argv[1:], args, available)

    progress = Progress(len(cells), args.quiet)
    todo = []
    for c in cells:
        folder = c.folder(root)
        if read_cell(folder) is not None:
            progress.say(f"{c.name}: finished earlier, skipped", count=True)
        else:
            todo.append(c)
    results: dict[str, dict] = {}

    def settle(cell: Cell, info: dict) -> None:
        results[cell.name] = info
        folder = cell.folder(root)
        if info["status"] == "done":
            progress.say(f"{cell.name}: done in {info['wall_s']:g}s, {outcome_text(cell, folder)}", count=True)
        else:
            progress.say(f"{cell.name}: {info['status']} ({info['reason']}); see {folder}/stderr.txt", count=True)
            _write_json(folder / "cell-failed.json", info)

    def fresh(cell: Cell) -> Path:
        folder = cell.folder(root)
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        return folder

    try:
        if args.backend == "ray":
            run_on_ray(args, todo, root, progress, settle, fresh)
        else:
            def one(cell: Cell) -> None:
                folder = fresh(cell)
                argv_cell = cli() + cell.argv(str(folder))
                progress.say(f"{cell.name}: started ({shlex.join(['beyond-grid'] + cell.argv(str(folder)))})")
                rc, wall = run_command(argv_cell, folder)
                settle(cell, finish_cell(cell, folder, rc, wall, shlex.join(["beyond-grid"] + cell.argv_of)))
            if args.jobs == 1:
                for c in todo:
                    one(c)
            else:
                with concurrent.futures.ThreadPoolExecutor(args.jobs) as ex:
                    for f in [ex.submit(one, c) for c in todo]:
                        f.result()
    except KeyboardInterrupt:
        print("interrupted: finished cells are kept; the same command goes on with the others", file=sys.stderr)
        return 130
    failed = [n for n, i in results.items() if i["status"] == "failed"]
    unavailable = [n for n, i in results.items() if i["status"] == "unavailable"]
    done = sum(1 for c in cells if read_cell(c.folder(root)) is not None)
    print(f"{done}/{len(cells)} cells finished in {root}" +
          (f"; failed: {', '.join(failed)}" if failed else "") +
          (f"; unavailable: {', '.join(unavailable)}" if unavailable else "") +
          f"; report: python -m experiments.report {root}", file=sys.stderr)
    return 1 if failed else 0


def run_on_ray(args, todo: list[Cell], root: Path, progress: Progress, settle, fresh) -> None:
    import ray
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(_remote_cell)
        pending = {}
        for c in todo:
            cpus = max(1, args.workers or 1) if c.method in ("search", "sketch") else 1
            pending[remote.options(num_cpus=cpus).remote(c.argv_of)] = c
            progress.say(f"{c.name}: sent to the cluster")
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            cell = pending.pop(ready[0])
            rc, wall, files = ray.get(ready[0])
            folder = fresh(cell)
            for rel, data in files.items():
                path = folder / rel
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            settle(cell, finish_cell(cell, folder, rc, wall, shlex.join(["beyond-grid"] + cell.argv_of)))
    finally:
        ray.shutdown()


def record_run(root: Path, argv: list[str], args, available: dict[str, str | None]) -> None:
    """DIR/run.json: every invocation (its command line), and the methods that could not run."""
    path = root / RUN_FILE
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    runs = data.get("runs") if isinstance(data.get("runs"), list) else []
    runs.append({"command": shlex.join(["python", "-m", "experiments.run", *argv]),
                 "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                 "games": args.game_list, "methods": args.method_list, "minutes": args.minutes,
                 "workers": args.workers, "seeds": args.seeds, "max_size": args.max_size,
                 "ppo_frames": args.ppo_frames, "backend": args.backend, "cpus": os.cpu_count()})
    unavailable = dict(data.get("unavailable") or {})
    for m, reason in available.items():
        if reason is None:
            unavailable.pop(m, None)
        else:
            unavailable[m] = reason
    _write_json(path, {"runs": runs, "unavailable": unavailable})


if __name__ == "__main__":
    sys.exit(main())
