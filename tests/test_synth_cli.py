"""`beyond-grid search` on a real game: its outputs, the antipattern list and
the counts, one-line errors, a clean end on Ctrl-C; and the progress picture."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from dsl.syntax import parse
from synth.antipatterns import ANTIPATTERNS
from synth.plot import progress_png

CLI = [sys.executable, "-m", "beyond_grid_cli"]
ROOT = Path(__file__).resolve().parents[1]


def run(*args, timeout=300):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def records(path):
    return [json.loads(line) for line in (path / "history.jsonl").read_text().splitlines()]


def test_search_writes_history_best_and_pictures(tmp_path):
    out = tmp_path / "run"
    p = run("search", "MouseCats", "--max-size", "4", "--seeds", "2", "--workers", "1", "--out", str(out),
            "--snapshot-every", "0.5")
    assert p.returncode == 0, p.stderr
    assert "best (size" in p.stdout and "held-out seeds" in p.stdout
    assert "BASELINE" in p.stderr
    # the game's own policy (size 47) is longer than the bound: the output says why it is not the best
    assert "size 47, scored min" in p.stdout and "longer than the size bound" in p.stdout
    recs = records(out)
    assert recs[0]["event"] == "start" and recs[1]["event"] == "baseline" and recs[-1]["event"] == "end"
    assert recs[-1]["stopped"] == "exhausted"
    for key in ("elapsed", "enumerated", "pruned", "pruned_by", "tested", "rollouts", "rollouts_per_test",
                "frames", "best_score", "best_program", "best_size"):
        assert key in recs[-1]
    summary = json.loads((out / "summary.json").read_text())
    best_text = (out / "best.dsl").read_text().strip()
    assert best_text == summary["best"]["program"] == recs[-1]["best_program"]
    assert parse(best_text).size == summary["best"]["size"]
    assert len(summary["heldout"]["scores"]) == 2
    assert summary["counters"]["tested"] == 11          # MouseCats' candidates up to length 4
    for pic in ("progress.png", "best.png"):
        with Image.open(out / pic) as im:
            assert im.size[0] > 100


def test_a_rerun_does_not_replace_a_checkpoint_unless_told(tmp_path):
    out = tmp_path / "run"
    small = ["--max-size", "3", "--seeds", "1", "--workers", "0", "--no-heldout", "--no-pictures",
             "--out", str(out)]
    assert run("search", "ButtonCats", *small).returncode == 0
    before = {f: (out / f).read_bytes() for f in ("state.json", "history.jsonl", "summary.json")}
    for cmd in (["search", "ButtonCats", *small],
                ["sketch", "ButtonCats", "(if n HOLE (goto button))", "--seeds", "1", "--max-size", "2",
                 "--out", str(out)],
                ["sketch", "ButtonCats", "--auto", "--seeds", "1", "--max-sketches", "1", "--out", str(out)],
                ["search", "ButtonCats", *small, "--resume", "--overwrite"]):
        r = run(*cmd)
        assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1, r.stderr
        assert ("--resume" in r.stderr or "--auto" in cmd) and "--overwrite" in r.stderr
        assert {f: (out / f).read_bytes() for f in before} == before       # nothing touched
    r = run("search", "ButtonCats", *small, "--overwrite")
    assert r.returncode == 0, r.stderr
    assert records(out)[0]["event"] == "start" and not records(out)[0].get("resumed")


@pytest.mark.parametrize("args, fragment", [
    (["search", "NoSuchGame", "--max-size", "3"], "unknown game"),
    (["search", "MouseCats", "--workers", "-1", "--max-size", "3"], "--workers"),
    (["search", "MouseCats", "--max-size", "0"], "--max-size"),
    (["search", "MouseCats", "--minutes", "0"], "--minutes"),
    (["search", "MouseCats", "--no-antipattern", "bogus", "--max-size", "3"], "unknown antipattern 'bogus'"),
    (["search", "MouseCats", "--address", "1.2.3.4:6379", "--max-size", "3"], "--address needs --backend ray"),
    (["search", "MouseCats", "--max-size", "3", "--out", "/proc/no/such/dir"], "cannot write"),
    (["search", "--max-size", "3"], "needs a GAME"),
])
def test_bad_input_is_one_line_and_status_2(args, fragment):
    p = run(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], p.stderr


def test_list_antipatterns_and_counts():
    p = run("search", "--list-antipatterns")
    assert p.returncode == 0
    lines = p.stdout.splitlines()
    assert [line.split()[0] for line in lines] == [r.name for r in ANTIPATTERNS]
    assert all(r.origin in line for r, line in zip(ANTIPATTERNS, lines))
    p = run("search", "MouseCats", "--counts", "--max-size", "6")
    assert p.returncode == 0, p.stderr
    assert "alignment-order" in p.stdout and "pattern (== none cat)" in p.stdout
    assert "(goto cat)" not in p.stdout


def test_ctrl_c_ends_cleanly_with_everything_written(tmp_path):
    out = tmp_path / "cut"
    # A shell ignores SIGINT in what it starts in the background (`make test &`), and
    # Python keeps an inherited SIG_IGN: give the search the terminal's default back.
    proc = subprocess.Popen(CLI + ["search", "MouseCats", "--seeds", "2", "--minutes", "5", "--workers", "2",
                                   "--out", str(out), "--no-pictures"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            hist = out / "history.jsonl"
            if hist.exists() and '"event": "baseline"' in hist.read_text():
                break
            time.sleep(0.2)
        else:
            pytest.fail("no baseline within two minutes")
        time.sleep(2.0)                  # candidates under way
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr      # everything written, and a script can tell
    recs = records(out)
    assert recs[-1]["event"] == "end" and recs[-1]["stopped"] == "interrupted"
    assert (out / "best.dsl").read_text().strip() == recs[-1]["best_program"]
    assert (out / "summary.json").exists() and (out / "progress.png").exists()
    assert "stopped (interrupted)" in stdout


def test_progress_picture_without_matplotlib(tmp_path):
    # the viz extra is optional: Pillow draws it when matplotlib is absent
    path = tmp_path / "p.png"
    which = progress_png([(0.5, 0.0), (3.0, 2.0), (9.0, 5.0)], 12.0, path, "test")
    assert which in ("pillow", "matplotlib")
    with Image.open(path) as im:
        assert im.size[0] >= 300
        if which == "pillow":
            # the step line is drawn in its colour
            assert (59, 111, 212) in {c for _n, c in im.convert("RGB").getcolors(1 << 20)}
