"""`beyond-grid search`: its outputs, its one-line errors, and a clean end on Ctrl-C."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from dsl.syntax import parse
from synth.antipatterns import NAMES
from synth.plot import progress_png
from tests.test_synth_search import TINY

CLI = [sys.executable, "-m", "beyond_grid"]
ROOT = Path(__file__).resolve().parents[1]


def run(*args, timeout=120):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=timeout, cwd=ROOT)


@pytest.fixture()
def spec_file(tmp_path):
    path = tmp_path / "tinychase.yaml"
    path.write_text(TINY)
    return str(path)


def records(path):
    return [json.loads(line) for line in (path / "history.jsonl").read_text().splitlines()]


def test_search_writes_history_best_and_pictures(spec_file, tmp_path):
    out = tmp_path / "run"
    p = run("search", spec_file, "--max-size", "5", "--workers", "1", "--out", str(out),
            "--snapshot-every", "0.5")
    assert p.returncode == 0, p.stderr
    assert "best (size" in p.stdout and "held-out seeds" in p.stdout
    assert "NEW" in p.stderr            # progress lines
    recs = records(out)
    assert recs[0]["event"] == "start" and recs[-1]["event"] == "end"
    assert recs[-1]["stopped"] == "exhausted"
    for key in ("elapsed", "enumerated", "pruned", "pruned_by", "tested", "rollouts", "rollouts_per_test",
                "frames", "best_score", "best_program", "best_size"):
        assert key in recs[-1]
    bests = [r for r in recs if r["event"] == "best"]
    assert bests
    summary = json.loads((out / "summary.json").read_text())
    best_text = (out / "best.dsl").read_text().strip()
    assert best_text == summary["best"]["program"] == bests[-1]["best_program"]
    assert parse(best_text).size == summary["best"]["size"]
    assert len(summary["heldout"]["scores"]) == 3
    assert summary["counters"]["rollouts"] == recs[-1]["rollouts"]
    for pic in ("progress.png", "best.png"):
        with Image.open(out / pic) as im:
            assert im.size[0] > 100


@pytest.mark.parametrize("args, fragment", [
    (["search", "NoSuchGame", "--max-size", "3"], "unknown game"),
    (["search", "Chase", "--workers", "-1", "--max-size", "3"], "--workers"),
    (["search", "Chase", "--max-size", "0"], "--max-size"),
    (["search", "Chase", "--minutes", "0"], "--minutes"),
    (["search", "Chase", "--no-antipattern", "bogus", "--max-size", "3"], "unknown antipattern 'bogus'"),
    (["search", "Chase", "--address", "1.2.3.4:6379", "--max-size", "3"], "--address needs --backend ray"),
    (["search", "Chase", "--max-size", "3", "--out", "/proc/no/such/dir"], "cannot write"),
    (["search", "--max-size", "3"], "needs a GAME"),
])
def test_bad_input_is_one_line_and_status_2(args, fragment):
    p = run(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], p.stderr


def test_unwritable_out_is_refused_before_searching(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    p = run("search", "Chase", "--max-size", "3", "--out", str(blocker / "sub"))
    assert p.returncode == 2 and "cannot write" in p.stderr


def test_list_antipatterns_and_counts():
    p = run("search", "--list-antipatterns")
    assert p.returncode == 0
    assert [line.split()[0] for line in p.stdout.splitlines()] == list(NAMES)
    p = run("search", "Chase", "--counts", "--max-size", "5")
    assert p.returncode == 0
    rows = [line.split() for line in p.stdout.splitlines()[2:7]]
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5]
    assert all(int(r[2]) <= int(r[1]) for r in rows) and int(rows[-1][2]) < int(rows[-1][1])
    assert "commutative-order" in p.stdout


def test_ctrl_c_ends_cleanly_with_everything_written(spec_file, tmp_path):
    out = tmp_path / "cut"
    # A shell ignores SIGINT in what it starts in the background (`make test &`), and
    # Python keeps an inherited SIG_IGN: give the search the terminal's default back.
    proc = subprocess.Popen(CLI + ["search", spec_file, "--minutes", "5", "--workers", "2", "--out", str(out),
                                   "--no-pictures"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 60
        while time.time() < deadline:
            hist = out / "history.jsonl"
            if hist.exists() and '"event": "best"' in hist.read_text():
                break
            time.sleep(0.2)
        else:
            pytest.fail("no best program within a minute")
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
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
