"""The paper's tables and figures, regenerated from a run's raw logs.

    python -m experiments.report DIR

reads the cells ``experiments.run`` left in DIR (DIR/<game>/<method>/) and
writes DIR/report.md, DIR/tables.csv, DIR/tables.tex and the figures
(DIR/figures/*.png, with matplotlib: the ``viz`` extra). Each table has the
paper's own numbers (experiments/paper.py) beside the run's. A method with
no finished cell is absent from every table and figure (not zero).

Normalisation (the paper's figure "best scores normalized per game relative
to Search"): in each game the trivial policy ``(go (dir self))`` (the run's
``trivial`` cell, on the run's seeds) is 0 and Search's best is 1; the
aggregate is the mean over the games where both exist and Search beats the
trivial policy. ``experiments.paper`` says why the zero is the trivial policy.
"""
from __future__ import annotations

import csv
import io
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from experiments import paper
from experiments.game_docs import recorded_scores
from experiments.paper import GAMES, LABELS, METHODS, mean, normalise

COLORS = {"search": "#d62728", "sketch": "#ff7f0e", "agent-sketch": "#9467bd", "agent-coding": "#17becf",
          "ppo": "#2ca02c"}


class ReportError(Exception):
    pass


# --- reading the cells -------------------------------------------------------------------
@dataclass
class CellData:
    game: str
    method: str
    score: float | None = None             # the best policy's min over the seeds
    mean: float | None = None              # ... and its mean
    tests: int | None = None               # policy tests
    program: str | None = None
    sizes: dict = field(default_factory=dict)          # expression-size statistics (name -> int)
    progress: list = field(default_factory=list)       # (seconds, best so far)
    frames_progress: list = field(default_factory=list)  # (simulator frames, best so far): search only
    curve: list = field(default_factory=list)          # ppo: [{frames, min, mean}]
    elapsed: float | None = None
    budget_s: float | None = None
    info: dict = field(default_factory=dict)           # cell.json


def _json(path: Path):
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except ValueError as exc:
        raise ReportError(f"{path}: not JSON ({exc})") from None


def _jsonl(path: Path) -> list[dict]:
    out = []
    try:
        text = path.read_text(errors="replace")
    except FileNotFoundError:
        return out
    for line in text.splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            rec = json.loads(line)
        except ValueError:
            continue                # a line a kill cut short
        if isinstance(rec, dict):
            out.append(rec)
    return out


def _num(x) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return float(x) if math.isfinite(x) else None


def _steps(points) -> list:
    """Keep the points where the best so far rises."""
    out: list = []
    for t, v in points:
        if v is None or t is None:
            continue
        if not out or v > out[-1][1]:
            out.append((float(t), float(v)))
    return out


_HOLE = re.compile(r"\b(HOLE|SUB)\b(?!:)")


def program_size(text: str | None) -> int | None:
    """The DSL size of a program or a sketch (each hole one node)."""
    if not isinstance(text, str):
        return None
    from dsl.errors import DslError
    from dsl.syntax import parse
    try:
        return parse(_HOLE.sub("HOLE:action", text), origin="policy").size
    except DslError:
        return None


def read_search_like(cell: CellData, folder: Path) -> None:
    s = _json(folder / "summary.json") or {}
    best = s.get("best") if isinstance(s.get("best"), dict) else None
    cell.score = _num(best.get("score")) if best else None
    cell.program = best.get("program") if best else None
    ev = s.get("eval") if isinstance(s.get("eval"), dict) else {}
    if best and isinstance(best.get("scores"), dict) and best["scores"]:
        vals = [_num(v) for v in best["scores"].values()]
        cell.mean = mean(vals)
    elif ev:
        cell.mean = _num(ev.get("mean"))
    counters = s.get("counters") if isinstance(s.get("counters"), dict) else {}
    tested = counters.get("tested", s.get("tested"))
    cell.tests = int(tested) if _num(tested) is not None else None
    cell.elapsed = _num(s.get("elapsed"))
    if cell.method == "search":
        if _num(s.get("size")):             # 0: nothing was enumerated (absent, not a size)
            cell.sizes["size"] = int(s["size"])
    else:
        sketches = [k for k in s.get("sketches") or [] if isinstance(k, dict)]
        bounds = [int(k["bound"]) for k in sketches if _num(k.get("bound")) is not None]
        sizes = [program_size(k.get("sketch")) for k in sketches]
        if bounds:
            cell.sizes["subexpr"] = max(bounds)
        if any(v is not None for v in sizes):
            cell.sizes["sketch"] = max(v for v in sizes if v is not None)
    hist = _jsonl(folder / "history.jsonl")
    cell.progress = _steps((_num(r.get("elapsed")), _num(r.get("best_score"))) for r in hist)
    cell.frames_progress = _steps((_num(r.get("frames")), _num(r.get("best_score"))) for r in hist)


def read_agent(cell: CellData, folder: Path) -> None:
    s = _json(folder / "summary.json") or {}
    cell.score = _num(s.get("score"))
    cell.program = s.get("best") if isinstance(s.get("best"), str) else None
    if isinstance(s.get("scores"), dict) and s["scores"]:
        cell.mean = mean(_num(v) for v in s["scores"].values())
    elif isinstance(s.get("scores"), list) and s["scores"]:
        cell.mean = mean(_num(v) for v in s["scores"])
    cell.tests = int(s["tests"]) if _num(s.get("tests")) is not None else None
    cell.elapsed = _num(s.get("elapsed"))
    points = []
    evaluated, bounds, sketch_sizes = [], [], []
    # the openai loop's log.jsonl, or a codex/claude run's tool session (session/log.jsonl, "params")
    log = folder / "log.jsonl" if (folder / "log.jsonl").exists() else folder / "session" / "log.jsonl"
    for r in _jsonl(log):
        if r.get("kind", "call") != "call" or "method" not in r or not r.get("ok"):
            continue
        res = r.get("result") if isinstance(r.get("result"), dict) else {}
        args = r.get("args", r.get("params"))
        args = args if isinstance(args, dict) else {}
        if r.get("method") == "evaluate":
            points.append((_num(r.get("t")), _num(res.get("min"))))
            if _num(res.get("size")) is not None:
                evaluated.append(int(res["size"]))
        elif r.get("method") == "sketch":
            top = res.get("best") if isinstance(res.get("best"), dict) else {}
            points.append((_num(r.get("t")), _num(top.get("score"))))
            b = args.get("max_size", 10)
            if _num(b) is not None:
                bounds.append(int(b))
            sz = program_size(args.get("sketch"))
            if sz is not None:
                sketch_sizes.append(sz)
            if top.get("policy"):
                psz = program_size(top.get("policy"))
                if psz is not None:
                    evaluated.append(psz)
        elif r.get("method") == "check" and _num(res.get("size")) is not None:
            evaluated.append(int(res["size"]))
    cell.progress = _steps(points)
    if cell.method == "agent-coding":
        if evaluated:
            cell.sizes["size"] = max(evaluated)
    else:
        if bounds:
            cell.sizes["subexpr"] = max(bounds)
        if sketch_sizes:
            cell.sizes["sketch"] = max(sketch_sizes)


def read_ppo(cell: CellData, folder: Path) -> None:
    r = _json(folder / "result.json") or {}
    curve = [c for c in r.get("curve") or [] if isinstance(c, dict) and _num(c.get("min")) is not None]
    cell.curve = curve
    if curve:
        # the best checkpoint by its minimum (the paper's bar: the best PPO minimum over the checkpoints)
        best = max(curve, key=lambda c: (c["min"], _num(c.get("mean")) or -math.inf))
        cell.score, cell.mean = float(best["min"]), _num(best.get("mean"))
        cell.info["final"] = curve[-1]
    cell.elapsed = _num(r.get("wall_s"))


def recorded_trivial(games) -> dict[str, float]:
    """The trivial policy's minimum over the evaluation seeds, per game, as
    recorded (tests/data/scores): the zero point of the paper's normalised
    scores (experiments.paper.normalise)."""
    return {g: min(recorded_scores(g)["trivial"]) for g in games}


@dataclass
class Run:
    root: Path
    games: list[str]
    cells: dict                      # (game, method) -> CellData
    trivial: dict                    # game -> min score of the trivial policy
    absent: dict                     # method -> why it has no cells (one line)
    failed: list                     # (game, method, reason)
    commands: list

    @property
    def methods(self) -> list[str]:
        return [m for m in METHODS if any(k[1] == m for k in self.cells)]

    def score(self, game: str, method: str) -> float | None:
        c = self.cells.get((game, method))
        return None if c is None else c.score

    def normalised(self, game: str, method: str) -> float | None:
        return normalise(self.score(game, method), self.score(game, "search"), self.trivial.get(game))


def load(root: Path) -> Run:
    if not root.is_dir():
        raise ReportError(f"{root}: no such folder (give the --out folder of python -m experiments.run)")
    run_info = _json(root / "run.json") or {}
    absent = dict(run_info.get("unavailable") or {})
    cells, trivial, failed = {}, {}, []
    seen_games = set()
    for gdir in sorted(p for p in root.iterdir() if p.is_dir() and p.name != "figures"):
        for mdir in sorted(p for p in gdir.iterdir() if p.is_dir()):
            method = mdir.name
            info = _json(mdir / "cell.json")
            if not (isinstance(info, dict) and info.get("status") == "done"):
                bad = _json(mdir / "cell-failed.json")
                if isinstance(bad, dict):
                    if bad.get("status") == "unavailable":
                        absent.setdefault(method, str(bad.get("reason")))
                    else:
                        failed.append((gdir.name, method, str(bad.get("reason"))))
                continue
            game = str(info.get("game") or gdir.name)
            seen_games.add(game)
            if method == "trivial":
                res = _json(mdir / "result.json") or {}
                if _num(res.get("min")) is not None:
                    trivial[game] = float(res["min"])
                continue
            if method not in METHODS:
                continue
            cell = CellData(game, method, info=info)
            budget = info.get("budget") if isinstance(info.get("budget"), dict) else {}
            if _num(budget.get("minutes")) is not None:
                cell.budget_s = 60.0 * float(budget["minutes"])
            if method in ("search", "sketch"):
                read_search_like(cell, mdir)
            elif method.startswith("agent-"):
                read_agent(cell, mdir)
            else:
                read_ppo(cell, mdir)
            cells[(game, method)] = cell
    for m in list(absent):
        if any(k[1] == m for k in cells):
            del absent[m]          # some of its cells did run
    games = [g for g in GAMES if g in seen_games] + sorted(g for g in seen_games if g not in GAMES)
    commands = [r.get("command") for r in run_info.get("runs") or [] if isinstance(r, dict)]
    return Run(root, games, cells, trivial, absent, failed, commands)


# --- tables ------------------------------------------------------------------------------
@dataclass
class Table:
    key: str
    title: str
    header: list
    rows: list                        # lists of cells (str or numbers or None)
    note: str = ""


def fmt(x, digits: int = 2) -> str:
    if x is None:
        return "—"
    if isinstance(x, tuple):
        return f"{fmt(x[0])} ({fmt(x[1])})"
    if isinstance(x, str):
        return x
    if isinstance(x, float) and not x.is_integer():
        return f"{x:.{digits}f}" if abs(x) < 1000 else f"{x:.0f}"
    return f"{int(x)}"


def r2(x: float | None) -> str | None:
    """A normalised value, always with two decimals."""
    return None if x is None else f"{x:.2f}"


def fmt_sci(x) -> str:
    if x is None:
        return "—"
    if x < 1000:
        return fmt(float(x), 1)
    e = int(math.floor(math.log10(x)))
    return f"{x / 10 ** e:.2f}e{e}"


def aggregate_table(run: Run) -> Table:
    games = run.games
    rows = []
    for m in run.methods:
        if m == "ppo":
            tests = None
        else:
            tests = mean(None if run.cells.get((g, m)) is None else run.cells[(g, m)].tests for g in games)
        norms = [run.normalised(g, m) for g in games]
        got = [v for v in norms if v is not None]
        paper_agg = paper.AGGREGATE.get(m)
        if m in paper.SCORES:
            pn = paper.paper_normalised(m, recorded_trivial(GAMES))
            paper_all = paper_agg[0] if paper_agg else mean(pn.values())
            paper_same = mean(pn.get(g) for g in games if g in pn)
        else:
            paper_all = paper_same = None
        rows.append([LABELS[m], r2(mean(got)), f"{len(got)}/{len(games)}", fmt_sci(tests),
                     r2(paper_all), r2(paper_same), fmt_sci(paper_agg[1]) if paper_agg else None])
    note = ("Normalised: per game, the trivial policy (go (dir self)) is 0 and Search is 1; the mean is over the "
            "games counted in 'games'. 'paper' is tab:aggregate-results (PPO: computed from the paper's per-game "
            "table, the figure's bars); 'paper, these games' is the paper's per-game table normalised the same way "
            "(with this engine's trivial scores on every seed) over this run's games. Policy tests: the mean per "
            "game.")
    return Table("aggregate", "Aggregate normalised score and policy tests",
                 ["Method", "normalised", "games", "policy tests", "paper", "paper, these games",
                  "paper policy tests"], rows, note)


def scores_table(run: Run) -> Table:
    rows = []
    for m in run.methods:
        rows.append([f"{LABELS[m]} (run)"] + [run.score(g, m) for g in run.games])
        if m in paper.SCORES:
            rows.append([f"{LABELS[m]} (paper)"] + [paper.SCORES[m].get(g) for g in run.games])
        if m == "ppo":
            rows.append(["PPO mean (run)"] + [None if run.cells.get((g, "ppo")) is None
                                              else run.cells[(g, "ppo")].mean for g in run.games])
            rows.append(["PPO avg. score (paper)"] + [paper.PPO_MEAN.get(g) for g in run.games])
    rows.append(["trivial policy (run)"] + [run.trivial.get(g) for g in run.games])
    note = ("The minimum over the game's seeds of each method's best policy (PPO: its best checkpoint by the "
            "minimum, and that checkpoint's mean).")
    return Table("scores", "Per-game scores", ["Method"] + run.games, rows, note)


def normalised_table(run: Run) -> Table:
    rows = []
    for m in run.methods:
        rows.append([f"{LABELS[m]} (run)"] + [r2(run.normalised(g, m)) for g in run.games])
        if m in paper.SCORES:
            pn = paper.paper_normalised(m, recorded_trivial(GAMES))
            rows.append([f"{LABELS[m]} (paper)"] + [r2(pn.get(g)) for g in run.games])
    return Table("normalised", "Per-game normalised scores", ["Method"] + run.games, rows,
                 "— where Search does no better than the trivial policy (no scale) or a score is missing.")


def sizes_table(run: Run) -> Table:
    rows = []
    spec = [("search", "size", "Search", "search"),
            ("sketch", "subexpr", "LLM-free sketching, subexpr", None),
            ("sketch", "sketch", "LLM-free sketching, sketch", None),
            ("agent-sketch", "subexpr", "Sketching, subexpr", "agent-sketch:subexpr"),
            ("agent-sketch", "sketch", "Sketching, sketch", "agent-sketch:sketch"),
            ("agent-coding", "size", "Coding agent", "agent-coding")]
    for m, stat, label, pkey in spec:
        if m not in run.methods:
            continue
        rows.append([f"{label} (run)"] + [None if run.cells.get((g, m)) is None
                                          else run.cells[(g, m)].sizes.get(stat) for g in run.games])
        if pkey:
            rows.append([f"{label} (paper)"] + [paper.EXPRESSION_SIZES[pkey].get(g) for g in run.games])
    note = ("Search: the largest size enumerated; sketching: the largest fragment bound searched (subexpr) and the "
            "largest sketch (each hole one node); coding agent: the largest policy it checked or scored.")
    return Table("sizes", "Maximum expression sizes", ["Method"] + run.games, rows, note)


def tool_calls_table(run: Run) -> Table | None:
    """The agentic-sketching tool calls, from agent_tools.accounting.tool_call_table(session_dir) where that
    exists (another part of the project); else None."""
    if "agent-sketch" not in run.methods:
        return None
    try:
        from agent_tools.accounting import ROWS, tool_call_table
    except ImportError:
        return None
    per_game: dict[str, dict] = {}
    for g in run.games:
        if (g, "agent-sketch") in run.cells:
            try:
                per_game[g] = tool_call_table(run.root / g / "agent-sketch")
            except ValueError:          # no call log in the cell
                continue
    if not per_game:
        return None
    games = [g for g in run.games if g in per_game]

    def value(t: dict, key: str):
        if key == "bound_increases":
            return (t.get("bound_increases"), t.get("bound_increases_immediate"))
        return t.get(key)

    rows = []
    for key, label in ROWS:
        if key == "best_score":
            continue
        vals = [value(per_game[g], key) for g in games]
        total: object = ((sum(v[0] or 0 for v in vals), sum(v[1] or 0 for v in vals)) if key == "bound_increases"
                         else sum(v or 0 for v in vals))
        rows.append([f"{label} (run)"] + vals + [total])
        if label in paper.TOOL_CALLS:
            rows.append([f"{label} (paper)"] + [paper.TOOL_CALLS[label].get(g) for g in games]
                        + [paper.TOOL_CALL_TOTALS[label]])
    return Table("tool_calls", "Agentic sketching tool calls", ["Statistic"] + games + ["Total"], rows,
                 "From agent_tools.accounting.tool_call_table on each agent-sketch cell; bound increases: all "
                 "(immediately consecutive).")


def tables(run: Run) -> list[Table]:
    out = [aggregate_table(run), scores_table(run), normalised_table(run), sizes_table(run)]
    tc = tool_calls_table(run)
    if tc is not None:
        out.append(tc)
    return [t for t in out if t.rows]


# --- writing -----------------------------------------------------------------------------
def markdown(t: Table) -> str:
    lines = [f"### {t.title}", "", "| " + " | ".join(map(str, t.header)) + " |",
             "|" + "|".join(["---"] + ["---:"] * (len(t.header) - 1)) + "|"]
    for r in t.rows:
        lines.append("| " + " | ".join(fmt(v) for v in r) + " |")
    if t.note:
        lines += ["", t.note]
    return "\n".join(lines) + "\n"


def _tex(s: str) -> str:
    return (s.replace("\\", r"\textbackslash{}").replace("&", r"\&").replace("%", r"\%").replace("_", r"\_")
            .replace("#", r"\#").replace("—", "--"))


def latex(t: Table) -> str:
    cols = "l" + "r" * (len(t.header) - 1)
    out = [f"% {t.title}", r"\begin{tabular}{" + cols + "}", r"\toprule",
           " & ".join(_tex(str(h)) for h in t.header) + r" \\", r"\midrule"]
    for r in t.rows:
        out.append(" & ".join(_tex(fmt(v)) for v in r) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}", ""]
    return "\n".join(out)


def write_csv(ts: list[Table], path: Path) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", "row", "column", "value"])
    for t in ts:
        for r in t.rows:
            for h, v in zip(t.header[1:], r[1:]):
                if isinstance(v, tuple):
                    v = f"{v[0]} ({v[1]})"
                w.writerow([t.key, r[0], h, "" if v is None else v])
    path.write_text(buf.getvalue())


# --- figures -----------------------------------------------------------------------------
def _plt():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


def _grid(plt, n: int):
    cols = 3 if n > 4 else n
    rows = max(1, math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    flat = [a for row in axes for a in row]
    for a in flat[n:]:
        a.axis("off")
    return fig, flat


def _step_xy(points, end: float | None):
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    if points and end is not None and end > xs[-1]:
        xs.append(end)
        ys.append(ys[-1])
    return xs, ys


SEARCH_METHODS = ("search", "sketch", "agent-sketch", "agent-coding")


def fig_progress(run: Run, plt, path: Path) -> bool:
    methods = [m for m in SEARCH_METHODS if m in run.methods]
    if not methods:
        return False
    fig, axes = _grid(plt, len(run.games))
    for ax, g in zip(axes, run.games):
        for m in methods:
            c = run.cells.get((g, m))
            if c is None or not c.progress:
                continue
            end = max(c.elapsed or 0.0, c.budget_s or 0.0) / 60.0
            xs, ys = _step_xy([(t / 60.0, v) for t, v in c.progress], end)
            ax.plot(xs, ys, drawstyle="steps-post", color=COLORS[m], label=LABELS[m])
            ax.plot(xs[:1], ys[:1], "o", color=COLORS[m], ms=3)        # the first policy scored
        ax.set_xlim(left=0)
        ax.set_title(g, fontsize=9)
        ax.set_xlabel("minutes", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], color=COLORS[m], label=LABELS[m]) for m in methods]
    spare = axes[len(run.games):]
    if spare:
        spare[0].legend(handles=handles, loc="center", fontsize=9, frameon=False)
    else:
        fig.legend(handles=handles, loc="upper right", fontsize=8)
    fig.suptitle("Best score (min over seeds) over time", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def normalised_progress(run: Run, method: str, times: list[float]) -> list[float | None]:
    """The mean over games of the method's best-so-far at each time, normalised
    against Search's final best (1) and the trivial policy (0); a game in which
    the method has no policy yet counts at the trivial policy's level."""
    out: list[float | None] = []
    scaled = [g for g in run.games if run.normalised(g, "search") is not None and (g, method) in run.cells]
    for t in times:
        vals = []
        for g in scaled:
            pts = [v for s, v in run.cells[(g, method)].progress if s <= t]
            score = pts[-1] if pts else run.trivial[g]
            vals.append(normalise(score, run.score(g, "search"), run.trivial[g]))
        out.append(mean(vals))
    return out


def fig_normalised_progress(run: Run, plt, path: Path) -> bool:
    methods = [m for m in SEARCH_METHODS if m in run.methods]
    ends = [max(c.elapsed or 0.0, c.budget_s or 0.0) for c in run.cells.values()
            if c.method in methods and run.normalised(c.game, "search") is not None]
    if not methods or not ends or "search" not in run.methods:
        return False
    end = max(ends)
    times = [end * k / 200 for k in range(201)]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    drawn = False
    for m in methods:
        ys = normalised_progress(run, m, times)
        pts = [(t / 60.0, y) for t, y in zip(times, ys) if y is not None]
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], color=COLORS[m], label=LABELS[m])
            drawn = True
    if not drawn:
        plt.close(fig)
        return False
    ax.set_xlabel("minutes")
    ax.set_ylabel("average normalised score")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def fig_ppo(run: Run, plt, path: Path) -> bool:
    games = [g for g in run.games if (g, "ppo") in run.cells and run.cells[(g, "ppo")].curve]
    if not games:
        return False
    fig, axes = _grid(plt, len(games))
    for ax, g in zip(axes, games):
        curve = run.cells[(g, "ppo")].curve
        xs = [c["frames"] for c in curve]
        ax.plot(xs, [c.get("mean") for c in curve], color="#FFA300", marker=".", label="PPO mean")
        ax.plot(xs, [c["min"] for c in curve], color="#16834F", marker=".", label="PPO min")
        s = run.cells.get((g, "search"))
        if s is not None and s.frames_progress:
            end = max(xs[-1] if xs else 0, s.frames_progress[-1][0])
            sx, sy = _step_xy(s.frames_progress, end)
            ax.plot(sx, sy, drawstyle="steps-post", color=COLORS["search"], label="Search (min)")
        ax.set_xscale("symlog", linthresh=1e4)
        ax.set_title(g, fontsize=9)
        ax.set_xlabel("simulator frames", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def fig_bars(run: Run, plt, path: Path) -> bool:
    methods = run.methods
    if "search" not in methods:
        return False
    labels = run.games + ["Average"]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(labels)), 3.8))
    width = 0.8 / len(methods)
    for k, m in enumerate(methods):
        vals = [run.normalised(g, m) for g in run.games]
        vals.append(mean(vals))
        xs = [i + (k - (len(methods) - 1) / 2) * width for i in range(len(labels))]
        keep = [(x, v) for x, v in zip(xs, vals) if v is not None]
        ax.bar([x for x, _ in keep], [v for _, v in keep], width, color=COLORS[m], label=LABELS[m])
    ax.axhline(1.0, color="#888", lw=0.8)
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel("normalised score (Search = 1)")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


FIGURES = (("progress.png", "Search progress over time, per game", fig_progress),
           ("normalised_progress.png", "Average normalised score over time", fig_normalised_progress),
           ("ppo_vs_search.png", "PPO learning curves against search (by simulator frames)", fig_ppo),
           ("normalised_bars.png", "Normalised best scores per game and their average", fig_bars))


def figures(run: Run, out: Path) -> tuple[list[tuple[str, str]], str | None]:
    plt = _plt()
    if plt is None:
        return [], "figures not drawn: matplotlib is not installed (pip install -e '.[viz]')"
    out.mkdir(parents=True, exist_ok=True)
    drawn = []
    for name, title, fn in FIGURES:
        if fn(run, plt, out / name):
            drawn.append((name, title))
        elif (out / name).exists():
            (out / name).unlink()       # a figure of an earlier report whose data is gone
    return drawn, None


# --- the report --------------------------------------------------------------------------
def report(root: Path) -> Path:
    run = load(root)
    if not run.cells:
        raise ReportError(f"{root}: no finished cell (run python -m experiments.run --out {root} first)")
    ts = tables(run)
    drawn, fig_note = figures(run, root / "figures")
    lines = ["# Experiments: the paper's tables from this run", ""]
    if run.commands:
        lines += ["Made by:", "", "```"] + [str(c) for c in run.commands] + \
                 ["python -m experiments.report " + str(root), "```", ""]
    lines += [f"Games: {len(run.games)} ({', '.join(run.games)}). Methods run: "
              f"{', '.join(LABELS[m] for m in run.methods) or 'none'}."]
    if run.absent:
        lines += ["", "Not run here, so absent from every table and figure (not zero):", ""]
        lines += [f"* {LABELS.get(m, m)}: {why}" for m, why in run.absent.items()]
    missing = [m for m in METHODS if m not in run.methods and m not in run.absent]
    if missing:
        lines += ["", "Not asked for: " + ", ".join(LABELS[m] for m in missing) + "."]
    if run.failed:
        lines += ["", "Cells that failed (absent; the same run command retries them):", ""]
        lines += [f"* {g} {m}: {why}" for g, m, why in run.failed]
    no_scale = [g for g in run.games if (g, "search") in run.cells and run.normalised(g, "search") is None]
    if no_scale:
        lines += ["", "No normalisation (Search's best is missing or no better than the trivial policy): "
                  + ", ".join(no_scale) + "."]
    lines.append("")
    for t in ts:
        lines.append(markdown(t))
    if drawn:
        lines += ["## Figures", ""]
        for name, title in drawn:
            lines += [f"{title}:", "", f"![{title}](figures/{name})", ""]
    if fig_note:
        lines += ["", fig_note, ""]
    lines += ["Tables as CSV: tables.csv (table, row, column, value); as LaTeX: tables.tex.", ""]
    (root / "report.md").write_text("\n".join(lines))
    write_csv(ts, root / "tables.csv")
    (root / "tables.tex").write_text("\n".join(latex(t) for t in ts))
    return root / "report.md"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        if argv in (["-h"], ["--help"]):
            print((__doc__ or "").strip())
            return 0
        print("error: usage: python -m experiments.report DIR (the --out folder of python -m experiments.run)",
              file=sys.stderr)
        return 2
    try:
        path = report(Path(argv[0]))
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}, {path.parent / 'tables.csv'}, {path.parent / 'tables.tex'}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:          # a closed pipe (| head) ends quietly
        sys.stderr.close()
        sys.exit(0)
