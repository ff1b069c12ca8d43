"""experiments.run and experiments.report: a tiny run end to end, resuming,
the report's numbers from synthetic raw logs (the normalisation), absent
methods absent, bad arguments; experiments.paper against the paper's text."""
import csv
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from experiments import paper, report, run

ROOT = Path(__file__).resolve().parents[1]
# the paper's source sits in shared/ beside the checkout (as CI lays it out)
PAPER = Path(__file__).resolve().parents[2] / "shared" / "paper" / "paper.tex"
TINY = ["--games", "MouseCats,ButtonCats", "--minutes", "0.5", "--max-size", "4", "--seeds", "2", "--workers", "0"]


def py(*args, env=None, timeout=600):
    e = {k: v for k, v in os.environ.items() if k not in ("OPENAI_BASE_URL", "OPENAI_MODEL")}
    e.update(env or {})
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT, env=e, timeout=timeout)


def table_rows(path: Path, key: str) -> dict:
    """tables.csv -> {(row, column): value} of one table."""
    with open(path) as f:
        return {(r["row"], r["column"]): r["value"] for r in csv.DictReader(f) if r["table"] == key}


# --- end to end --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "run"
    r = py("-m", "experiments.run", *TINY, "--methods", "search,agent-coding", "--out", str(out))
    return out, r


def test_run_and_report_end_to_end(tiny_run):
    out, r = tiny_run
    assert r.returncode == 0, r.stderr[-3000:]
    # progress lines, the absent method in one line
    assert "MouseCats search: done" in r.stderr and "ButtonCats search: done" in r.stderr
    assert "agent-coding: not available here" in r.stderr and "OPENAI_BASE_URL" in r.stderr
    for g in ("MouseCats", "ButtonCats"):
        cell = out / g / "search"
        info = json.loads((cell / "cell.json").read_text())
        assert info["status"] == "done" and info["budget"]["minutes"] == 0.5
        assert "--max-size 4" in info["command"] and "--seeds 2" in info["command"]
        for f in ("summary.json", "history.jsonl", "stderr.txt", "stdout.txt"):
            assert (cell / f).exists(), f
        triv = json.loads((out / g / "trivial" / "result.json").read_text())
        assert len(triv["seeds"]) == 2 and triv["policy"] == "(go (dir self))"
        assert not (out / g / "agent-coding").exists()
    rr = py("-m", "experiments.report", str(out))
    assert rr.returncode == 0, rr.stderr
    text = (out / "report.md").read_text()
    assert "python -m experiments.run --games MouseCats,ButtonCats" in text
    assert "Coding agent: needs a model endpoint" in text
    assert "| Coding agent (run)" not in text and "| Coding agent |" not in text
    summary = json.loads((out / "ButtonCats" / "search" / "summary.json").read_text())
    rows = table_rows(out / "tables.csv", "scores")
    assert float(rows[("Search (run)", "ButtonCats")]) == summary["best"]["score"]
    assert float(rows[("Search (paper)", "ButtonCats")]) == paper.SCORES["search"]["ButtonCats"]
    agg = table_rows(out / "tables.csv", "aggregate")
    tests = [json.loads((out / g / "search" / "summary.json").read_text())["counters"]["tested"]
             for g in ("MouseCats", "ButtonCats")]
    assert float(agg[("Search", "policy tests")]) == pytest.approx(sum(tests) / 2, abs=0.05)
    assert (out / "tables.tex").read_text().count(r"\begin{tabular}") >= 3


def test_finished_cells_are_skipped_and_unfinished_ones_run_again(tiny_run):
    out, r = tiny_run
    assert r.returncode == 0, r.stderr[-3000:]
    mc = out / "MouseCats" / "search" / "summary.json"
    bc_cell = out / "ButtonCats" / "search"
    before = mc.stat().st_mtime_ns
    (bc_cell / "cell.json").unlink()            # as if the run had been killed during this cell
    (bc_cell / "leftover.txt").write_text("from the interrupted attempt")
    r2 = py("-m", "experiments.run", *TINY, "--methods", "search", "--jobs", "2", "--out", str(out))
    assert r2.returncode == 0, r2.stderr[-3000:]
    assert "MouseCats search: finished earlier, skipped" in r2.stderr
    assert "MouseCats trivial: finished earlier, skipped" in r2.stderr
    assert "ButtonCats search: done" in r2.stderr
    assert mc.stat().st_mtime_ns == before
    assert (bc_cell / "cell.json").exists() and not (bc_cell / "leftover.txt").exists()
    runs = json.loads((out / "run.json").read_text())["runs"]
    assert len(runs) == 2 and runs[1]["methods"] == ["search"]


def sketch_available() -> bool:
    r = py("-m", "beyond_grid_cli", "sketch", "--help")
    return "--auto" in r.stdout


def test_llm_free_sketching_cell_or_not_available(tmp_path):
    out = tmp_path / "sk"
    r = py("-m", "experiments.run", "--games", "MouseCats", "--methods", "sketch", "--minutes", "0.1",
           "--max-size", "3", "--seeds", "2", "--workers", "0", "--out", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    if not sketch_available():
        assert "sketch: not available here" in r.stderr and "--auto" in r.stderr
        assert not (out / "MouseCats" / "sketch").exists()
        return
    summary = json.loads((out / "MouseCats" / "sketch" / "summary.json").read_text())
    assert report.main([str(out)]) == 0
    rows = table_rows(out / "tables.csv", "scores")
    want = summary["best"]["score"] if summary.get("best") else None
    got = rows[("LLM-free sketching (run)", "MouseCats")]
    assert (got == "" and want is None) or float(got) == want


# --- the report from synthetic raw logs --------------------------------------------------
def cell(root: Path, game: str, method: str, files: dict, minutes=20):
    d = root / game / method
    d.mkdir(parents=True)
    for name, data in files.items():
        if name.endswith(".jsonl"):
            (d / name).write_text("".join(json.dumps(r) + "\n" for r in data))
        else:
            (d / name).write_text(json.dumps(data))
    (d / "cell.json").write_text(json.dumps({"status": "done", "game": game, "method": method,
                                             "budget": {"minutes": minutes}}))


def search_files(score, tests, size, points, sketches=None):
    summary = {"best": {"program": "(goto cat)", "score": score, "size": 2, "scores": {"3": score, "4": score + 2}},
               "counters": {"tested": tests}, "size": size, "elapsed": 60.0}
    if sketches is not None:
        summary["sketches"] = sketches
    hist = [{"event": "start", "elapsed": 0.0, "best_score": None, "frames": 0}]
    hist += [{"event": "best", "elapsed": t, "best_score": v, "frames": 1000 * (i + 1)}
             for i, (t, v) in enumerate(points)]
    return {"summary.json": summary, "history.jsonl": hist}


@pytest.fixture()
def synthetic(tmp_path):
    root = tmp_path / "syn"
    # game A: trivial 10, search 30 -> sketch 40 is 1.5, coding 20 is 0.5, ppo 60 is 2.5
    # game B: trivial 0, search 4 -> sketch 2 is 0.5, coding 4 is 1.0, no ppo cell
    # game C: search no better than trivial: no scale, left out of every mean
    for g, triv in (("MouseCats", 10), ("Chase", 0), ("Seek", 3)):
        cell(root, g, "trivial", {"result.json": {"min": triv, "mean": triv + 1, "scores": [triv]}})
    cell(root, "MouseCats", "search", search_files(30, 1000, 9, [(5, 12), (50, 30)]))
    cell(root, "Chase", "search", search_files(4, 3000, 21, [(100, 4)]))
    cell(root, "Seek", "search", search_files(3, 50, 5, [(1, 3)]))
    sk = [{"sketch": "(if HOLE:bool (goto cat) (go (dir self)))", "bound": 6},
          {"sketch": "(go HOLE:vector)", "bound": 8}]
    cell(root, "MouseCats", "sketch", search_files(40, 100, 30, [(10, 40)], sketches=sk))
    cell(root, "Chase", "sketch", search_files(2, 300, 30, [(10, 2)], sketches=sk[:1]))
    for g, score, size in (("MouseCats", 20, 7), ("Chase", 4, 12)):
        log = [{"kind": "start", "t": 0},
               {"kind": "call", "t": 30.0, "method": "evaluate", "ok": True, "result": {"min": score - 1, "size": 3}},
               {"kind": "call", "t": 90.0, "method": "evaluate", "ok": True, "result": {"min": score, "size": size}},
               {"kind": "call", "t": 95.0, "method": "evaluate", "ok": False, "result": None}]
        cell(root, g, "agent-coding", {"summary.json": {"score": score, "scores": [score, score + 4], "tests": 2,
                                                        "size": size, "elapsed": 100.0},
                                       "log.jsonl": log})
    cell(root, "MouseCats", "ppo", {"result.json": {"curve": [{"frames": 0, "min": 5, "mean": 9},
                                                              {"frames": 1e6, "min": 60, "mean": 80},
                                                              {"frames": 2e6, "min": 50, "mean": 90}],
                                                    "final": {"frames": 2e6, "min": 50, "mean": 90}}})
    (root / "run.json").write_text(json.dumps({"runs": [{"command": "python -m experiments.run --games x"}],
                                               "unavailable": {"agent-sketch": "needs a model endpoint"}}))
    return root


def test_report_numbers_from_synthetic_logs(synthetic):
    assert report.main([str(synthetic)]) == 0
    csvp = synthetic / "tables.csv"
    norm = table_rows(csvp, "normalised")
    assert float(norm[("LLM-free sketching (run)", "MouseCats")]) == pytest.approx(1.5)
    assert float(norm[("LLM-free sketching (run)", "Chase")]) == pytest.approx(0.5)
    assert float(norm[("Coding agent (run)", "MouseCats")]) == pytest.approx(0.5)
    assert float(norm[("Coding agent (run)", "Chase")]) == pytest.approx(1.0)
    assert float(norm[("PPO (run)", "MouseCats")]) == pytest.approx(2.5)       # the best checkpoint's min, 60
    assert norm[("Search (run)", "Seek")] == ""                                 # no scale
    agg = table_rows(csvp, "aggregate")
    assert float(agg[("LLM-free sketching", "normalised")]) == pytest.approx(1.0)    # (1.5 + 0.5) / 2
    assert float(agg[("Coding agent", "normalised")]) == pytest.approx(0.75)
    assert float(agg[("Search", "normalised")]) == pytest.approx(1.0)
    assert agg[("Search", "games")] == "2/3" and agg[("PPO", "games")] == "1/3"
    assert float(agg[("Search", "policy tests")]) == pytest.approx((1000 + 3000 + 50) / 3, abs=0.05)
    assert float(agg[("Coding agent", "paper")]) == 0.76 and float(agg[("Search", "paper")]) == 1.0
    assert agg[("LLM-free sketching", "paper")] == ""                           # not a method of the paper's
    # the paper's per-game table normalised over this run's games
    pn = paper.paper_normalised("agent-coding", report.recorded_trivial(paper.GAMES))
    want = (pn["MouseCats"] + pn["Chase"] + pn["Seek"]) / 3
    assert float(agg[("Coding agent", "paper, these games")]) == pytest.approx(want, abs=0.005)
    scores = table_rows(csvp, "scores")
    assert float(scores[("PPO (run)", "MouseCats")]) == 60 and float(scores[("PPO mean (run)", "MouseCats")]) == 80
    assert scores[("PPO (run)", "Chase")] == ""
    assert float(scores[("Coding agent (run)", "Chase")]) == 4
    assert float(scores[("trivial policy (run)", "Seek")]) == 3
    sizes = table_rows(csvp, "sizes")
    assert float(sizes[("Search (run)", "Chase")]) == 21
    assert float(sizes[("LLM-free sketching, subexpr (run)", "MouseCats")]) == 8
    assert float(sizes[("LLM-free sketching, sketch (run)", "MouseCats")]) == 7   # (if HOLE (goto cat) (go (dir self)))
    assert float(sizes[("Coding agent (run)", "Chase")]) == 12
    assert float(sizes[("Coding agent (paper)", "Chase")]) == paper.EXPRESSION_SIZES["agent-coding"]["Chase"]
    text = (synthetic / "report.md").read_text()
    # absent: asked for but not runnable, and never asked for
    assert "Agentic sketching: needs a model endpoint" in text
    assert "| Agentic sketching" not in text
    assert "No normalisation" in text and "Seek" in text


def test_normalised_progress_over_time(synthetic):
    run_ = report.load(synthetic)
    # before any policy a game counts at the trivial level (0); the search reaches 1 in both games
    ys = report.normalised_progress(run_, "search", [0.0, 5.0, 60.0, 100.0])
    assert ys[0] == pytest.approx(0.0)
    assert ys[1] == pytest.approx(((12 - 10) / 20 + 0.0) / 2)
    assert ys[2] == pytest.approx((1.0 + 0.0) / 2)
    assert ys[3] == pytest.approx(1.0)
    coding = report.normalised_progress(run_, "agent-coding", [100.0])
    assert coding == [pytest.approx(0.75)]


def test_figures_or_one_line_why_not(synthetic):
    assert report.main([str(synthetic)]) == 0
    text = (synthetic / "report.md").read_text()
    if importlib.util.find_spec("matplotlib") is None:
        assert "figures not drawn: matplotlib is not installed" in text
        return
    for name in ("progress.png", "normalised_progress.png", "ppo_vs_search.png", "normalised_bars.png"):
        p = synthetic / "figures" / name
        assert p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"figures/{name}" in text


def test_a_method_with_no_cell_has_no_figure_or_row(synthetic, tmp_path):
    import shutil
    for g in ("MouseCats",):
        shutil.rmtree(synthetic / g / "ppo")
    assert report.main([str(synthetic)]) == 0
    text = (synthetic / "report.md").read_text()
    assert "| PPO" not in text and "ppo_vs_search.png" not in text
    assert not (synthetic / "figures" / "ppo_vs_search.png").exists()


def test_failed_cells_are_listed_not_zero(synthetic):
    d = synthetic / "Chase" / "ppo"
    d.mkdir()
    (d / "cell-failed.json").write_text(json.dumps({"status": "failed", "reason": "RuntimeError: boom"}))
    assert report.main([str(synthetic)]) == 0
    text = (synthetic / "report.md").read_text()
    assert "Chase ppo: RuntimeError: boom" in text
    assert table_rows(synthetic / "tables.csv", "scores")[("PPO (run)", "Chase")] == ""


def test_agentic_sketching_sizes_and_tool_calls(synthetic):
    sk = "(if HOLE:bool (goto cat) (go (dir self)))"
    log = [{"kind": "start", "t": 0},
           {"kind": "call", "t": 10.0, "method": "sketch", "ok": True, "args": {"sketch": sk, "max_size": 6},
            "result": {"sketch": sk, "tested": 40, "best": {"policy": "(goto cat)", "score": 25}}, "tests": 40},
           {"kind": "call", "t": 20.0, "method": "sketch", "ok": True, "args": {"sketch": sk, "max_size": 8},
            "result": {"sketch": sk, "tested": 60, "best": {"policy": "(goto cat)", "score": 35}}, "tests": 100},
           {"kind": "call", "t": 25.0, "method": "sketch", "ok": False, "args": {"sketch": "(go"}, "tests": 100},
           {"kind": "call", "t": 30.0, "method": "evaluate", "ok": True, "result": {"min": 30, "size": 2},
            "tests": 101}]
    cell(synthetic, "MouseCats", "agent-sketch",
         {"summary.json": {"score": 35, "scores": [35, 37], "tests": 101, "size": 2}, "log.jsonl": log})
    assert report.main([str(synthetic)]) == 0
    csvp = synthetic / "tables.csv"
    assert float(table_rows(csvp, "normalised")[("Agentic sketching (run)", "MouseCats")]) == pytest.approx(1.25)
    sizes = table_rows(csvp, "sizes")
    assert float(sizes[("Sketching, subexpr (run)", "MouseCats")]) == 8
    assert float(sizes[("Sketching, sketch (run)", "MouseCats")]) == 7
    assert sizes[("Sketching, sketch (run)", "Chase")] == ""
    text = (synthetic / "report.md").read_text()
    assert "Agentic sketching: needs a model endpoint" not in text     # it has a cell now
    if importlib.util.find_spec("agent_tools.accounting") is None:
        assert "tool_calls" not in {r["table"] for r in csv.DictReader(Path(csvp).read_text().splitlines())}
        return
    calls = table_rows(csvp, "tool_calls")
    assert calls[("Search attempts (run)", "MouseCats")] == "3"
    assert calls[("Valid searches (run)", "MouseCats")] == "2"
    assert calls[("Distinct sketches (run)", "MouseCats")] == "1"
    assert calls[("Direct policy evals (run)", "MouseCats")] == "1"
    assert calls[("Bound increases (imm.) (run)", "MouseCats")] == "1 (1)"
    assert calls[("Search attempts (paper)", "MouseCats")] == str(paper.TOOL_CALLS["Search attempts"]["MouseCats"])


def test_sketch_sizes_count_a_hole_as_one_node():
    assert report.program_size("(if n HOLE (goto cheese))") == 5
    assert report.program_size("(go HOLE:vector)") == 2
    assert report.program_size("(goto") is None


# --- the paper's numbers -----------------------------------------------------------------
def test_paper_numbers_are_the_papers():
    if not PAPER.exists():
        assert os.environ.get("CI") != "true", f"{PAPER} is missing: CI must check the transcribed numbers"
        pytest.skip(f"{PAPER} is not here")
    tex = PAPER.read_text()
    flat = " ".join(tex.replace(r"\textbf{", "").replace("}", "").replace("&", " & ").split())
    for label, key in (("Search", "search"), ("Coding agent", "agent-coding"),
                       ("Agentic sketching", "agent-sketch"), ("PPO", "ppo")):
        row = " & ".join(str(v) for v in paper.SCORES[key].values())
        assert f"{label} & {row}" in flat, label
    assert "PPO avg. score & " + " & ".join(f"{v:.1f}" for v in paper.PPO_MEAN.values()) in flat
    for label, key in (("Search", "search"), ("Sketching, subexpr", "agent-sketch:subexpr"),
                       ("Sketching, sketch", "agent-sketch:sketch"), ("Coding agent", "agent-coding")):
        assert f"{label} & " + " & ".join(str(v) for v in paper.EXPRESSION_SIZES[key].values()) in flat, label
    assert r"Coding agent & 0.76 & $5.39 \times 10^2$" in flat
    assert r"Agentic sketching & 1.23 & $1.71 \times 10^5$" in flat
    assert "Search attempts & " + " & ".join(map(str, paper.TOOL_CALLS["Search attempts"].values())) + " & 213" in flat


def test_the_normalisation_reproduces_the_papers_aggregate():
    coding = paper.mean(paper.paper_normalised("agent-coding", report.recorded_trivial(paper.GAMES)).values())
    sketching = paper.mean(paper.paper_normalised("agent-sketch", report.recorded_trivial(paper.GAMES)).values())
    assert round(coding, 2) == paper.AGGREGATE["agent-coding"][0]
    assert abs(sketching - paper.AGGREGATE["agent-sketch"][0]) < 0.01
    # the plain ratio score / Search does not (0.78, 1.14)
    ratio = paper.mean(paper.SCORES["agent-sketch"][g] / paper.SCORES["search"][g] for g in paper.GAMES)
    assert abs(ratio - paper.AGGREGATE["agent-sketch"][0]) > 0.05
    assert paper.normalise(5, 5, 5) is None and paper.normalise(None, 5, 0) is None
    assert paper.normalise(-1, 4, -6) == pytest.approx(0.5)


# --- bad input ---------------------------------------------------------------------------
@pytest.mark.parametrize("argv, words", [
    (["--games", "Nope"], "unknown game 'Nope'"),
    (["--games", ","], "no game"),
    (["--methods", "search,magic"], "unknown method 'magic'"),
    (["--minutes", "0"], "--minutes"),
    (["--minutes", "nan"], "--minutes"),
    (["--workers", "-1"], "--workers"),
    (["--seeds", "0"], "--seeds"),
    (["--jobs", "0"], "--jobs"),
    (["--ppo-frames", "-5"], "--ppo-frames"),
    (["--minutes", "abc"], "invalid float value"),
    (["--bogus"], "unrecognized arguments"),
    (["--address", "x:1"], "only with --backend ray"),
])
def test_bad_arguments_exit_2_with_one_line(argv, words, capsys, tmp_path):
    assert run.main(argv + ["--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and words in err, err
    assert not (tmp_path / "o").exists()


def test_out_that_is_a_file_exits_2(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert run.main(["--out", str(f)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_ray_backend_without_ray_says_so(monkeypatch, tmp_path, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(run.importlib.util, "find_spec", lambda name, *a: None if name == "ray" else real(name, *a))
    assert run.main(["--backend", "ray", "--games", "Chase", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "ray is not installed" in err


@pytest.mark.parametrize("argv", [[], ["a", "b"], ["--nope"]])
def test_report_usage_exits_2(argv, capsys):
    assert report.main(argv) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_report_of_a_missing_or_empty_folder_exits_2(tmp_path, capsys):
    assert report.main([str(tmp_path / "missing")]) == 2
    assert "no such folder" in capsys.readouterr().err
    assert report.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no finished cell" in err


def test_a_broken_summary_is_one_line(synthetic, capsys):
    (synthetic / "Chase" / "search" / "summary.json").write_text("{not json")
    assert report.main([str(synthetic)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Chase/search/summary.json: not JSON" in err


def test_unavailable_methods_make_no_cells(tmp_path):
    args = run.parse_args(["--games", "Chase", "--methods", "search,agent-sketch", "--out", str(tmp_path)])
    cells = run.make_cells(args, {"search": None, "agent-sketch": "needs a model endpoint"})
    assert [c.method for c in cells] == ["trivial", "search"]
    args = run.parse_args(["--games", "all", "--methods", "ppo", "--ppo-frames", "1e4", "--out", str(tmp_path)])
    cells = run.make_cells(args, {"ppo": None})
    assert [c.game for c in cells if c.method == "ppo"] == list(paper.GAMES)
    ppo = next(c for c in cells if c.method == "ppo")
    assert ppo.argv("D")[:4] == ["ppo", "ButtonCats", "--frames", "10000"] and "D" in ppo.argv("D")


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed (the cluster extra)")
def test_ray_backend_runs_cells(tmp_path):
    out = tmp_path / "ray"
    # the size bound ends the search (a handful of candidates); the budget only guards a loaded machine
    r = py("-m", "experiments.run", "--games", "MouseCats", "--methods", "search", "--minutes", "5",
           "--max-size", "3", "--seeds", "2", "--workers", "0", "--backend", "ray", "--out", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    assert json.loads((out / "MouseCats" / "search" / "cell.json").read_text())["status"] == "done"
    assert json.loads((out / "MouseCats" / "search" / "summary.json").read_text())["best"] is not None
