"""What a search leaves in its output directory, and its progress lines.

    history.jsonl   one JSON object a line: start, the baseline, every new
                    best, periodic snapshots, errors, worker replacements,
                    resumes, end (written and flushed as they come, so an
                    interrupted search leaves everything; a resumed search
                    appends to it)
    state.json      the checkpoint `--resume` goes on from (written by the
                    search, atomically, about every second)
    best.dsl        the best program so far (rewritten on every new best)
    summary.json    the result: best, baseline, discoveries, best per length,
                    scores on the search and held-out seeds, counters, timing,
                    expressions per size
    progress.png    best score over time
    best.png        the best program's episode on the first seed, in one picture
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path


def _fmt(v) -> str:
    if v is None:
        return "-"
    return str(int(v)) if float(v).is_integer() else f"{v:.2f}"


class Recorder:
    """Receives the search's records (call it with each); writes the files."""

    def __init__(self, out_dir: str | Path, stream=sys.stderr, quiet: bool = False, append: bool = False):
        """`append`: a resumed search's recorder: history.jsonl goes on (after
        a line a kill cut short) and the progress points are read back."""
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.points: list[tuple[float, float]] = []
        path = self.dir / "history.jsonl"
        cut = False
        if append and path.exists():
            text = path.read_text(encoding="utf-8", errors="replace")
            cut = bool(text) and not text.endswith("\n")
            for line in text.splitlines():
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue            # the line a kill cut short
                if (isinstance(rec, dict) and rec.get("event") in ("baseline", "best")
                        and rec.get("best_program") is not None):
                    self.points.append((rec["elapsed"], rec["best_score"]))
        self.history = open(path, "a" if append else "w", encoding="utf-8")  # noqa: SIM115 (open for the run)
        if cut:
            self.history.write("\n")
        self.stream = stream
        self.quiet = quiet
        self.checkpoint = self.dir / "state.json"

    def __call__(self, rec: dict):
        self.history.write(json.dumps(rec) + "\n")
        self.history.flush()
        event = rec["event"]
        if event in ("baseline", "best") and rec["best_program"] is not None:
            # (a baseline longer than the search's bound is no best: not written)
            self.points.append((rec["elapsed"], rec["best_score"]))
            _write_atomic(self.dir / "best.dsl", rec["best_program"] + "\n")
        if event == "worker" and not self.quiet:
            self.stream.write(f"[{rec['elapsed']:7.1f}s] {rec['message']}\n")
            self.stream.flush()
        elif event == "resume" and not self.quiet:
            self.stream.write(f"[{rec['elapsed']:7.1f}s] resumed: {rec['settled']} candidates settled, "
                              f"best {_fmt(rec['best_score'])} {rec['best_program'] or ''}\n")
            self.stream.flush()
        if not self.quiet and event in ("baseline", "best", "snapshot", "error"):
            self.stream.write(self.line(rec) + "\n")
            self.stream.flush()

    @staticmethod
    def line(rec: dict) -> str:
        rpt = rec["rollouts_per_test"]
        head = (f"[{rec['elapsed']:7.1f}s] size {rec['size']:2d}  tested {rec['tested']:6d}  "
                f"rollouts/test {rpt if rpt is not None else '-'}  best {_fmt(rec['best_score'])}")
        if rec["event"] == "error":
            return head + f"  error on {rec['program']}: {rec['error']}"
        if rec["event"] == "baseline":
            return head + f"  BASELINE {_fmt(rec['score'])} (size {rec['length']}) {rec['program']}"
        mark = "  NEW " if rec["event"] == "best" else "  "
        return head + mark + (rec["best_program"] or "")

    def finish(self, result, draw=None, picture: bool = True) -> list[str]:
        """Write the summary and pictures; returns the files written.
        `draw(program, path)` draws best.png (the CLI's: synth renders nothing)."""
        self.history.close()
        written = [str(self.dir / "history.jsonl")]
        summary = result.to_json()
        _write_atomic(self.dir / "summary.json", json.dumps(summary, indent=2) + "\n")
        written.append(str(self.dir / "summary.json"))
        if result.best is not None:
            written.append(str(self.dir / "best.dsl"))
        from synth.plot import progress_png
        progress_png(self.points, result.elapsed, self.dir / "progress.png",
                     f"{result.game}: best score over time")
        written.append(str(self.dir / "progress.png"))
        if picture and draw is not None and result.best is not None:
            draw(result.best.program, self.dir / "best.png")
            written.append(str(self.dir / "best.png"))
        if self.checkpoint.exists():
            written.append(str(self.checkpoint))
        return written


def _write_atomic(path: Path, text: str):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


__all__ = ["Recorder"]
