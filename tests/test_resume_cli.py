"""`beyond-grid search --resume` on a real game, and a worker killed under
the CLI: MouseCats to size 13 on 3 seeds (a few thousand tests: smaller
searches ended before the signal came, once the native engine got fast),
interrupted by SIGINT or SIGKILL mid-search and resumed from its folder,
or with one worker process killed, ends with the uninterrupted search's best, discoveries, best per length and
test count; history.jsonl is appended to."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

CLI = [sys.executable, "-m", "beyond_grid_cli"]
ROOT = Path(__file__).resolve().parents[1]
MAX_SIZE = "13"
ARGS = ["search", "MouseCats", "--max-size", MAX_SIZE, "--seeds", "3", "--workers", "2", "--no-heldout",
        "--no-pictures", "--snapshot-every", "1"]

pytestmark = pytest.mark.slow


def start(out, *extra):
    return subprocess.Popen(CLI + ARGS + ["--out", str(out), *extra], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def finish(proc, timeout=300):
    try:
        return proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def events(out):
    path = out / "history.jsonl"
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line)["event"])
        except ValueError:
            out.append(None)
    return out


def wait_for_bests(out, n, proc, limit=120):
    deadline = time.time() + limit
    while time.time() < deadline:
        if events(out).count("best") >= n:
            return
        if proc.poll() is not None:
            pytest.fail(f"the search ended first: {proc.stderr.read()}")
        time.sleep(0.05)
    pytest.fail(f"fewer than {n} discoveries within {limit} s")


def outcome(out):
    s = json.loads((out / "summary.json").read_text())
    return (s["best"]["program"], s["best"]["score"], s["counters"]["tested"],
            [(d["program"], d["score"], d["index"], d["tests"]) for d in s["discoveries"]],
            [(r["length"], r["program"], r["score"]) for r in s["by_length"]], s["stopped"])


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    _, err = finish(start(out))
    assert (out / "summary.json").exists(), err
    got = outcome(out)
    # interrupted at its second best, a run must find at least one more after resuming
    assert got[-1] == "exhausted" and len(got[3]) >= 3
    return got


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_interrupted_search_resumes_to_the_same_result(tmp_path, whole, sig):
    out = tmp_path / "run"
    proc = start(out)
    wait_for_bests(out, 2, proc)
    proc.send_signal(sig)
    finish(proc)
    assert proc.returncode == (130 if sig == signal.SIGINT else -signal.SIGKILL)
    before = events(out)
    state = json.loads((out / "state.json").read_text())
    assert 0 < state["settled"] < whole[2]
    proc = start(out, "--resume")
    stdout, stderr = finish(proc)
    assert proc.returncode == 0, stderr
    assert "resumed:" in stderr
    assert outcome(out) == whole
    after = events(out)
    assert after[: len(before)] == before and after[len(before):][:2] == ["start", "resume"]
    assert after[-1] == "end"


def test_resume_with_other_options_or_nothing_to_resume_is_one_line(tmp_path, whole):
    out = tmp_path / "none"
    r = subprocess.run(CLI + ARGS + ["--out", str(out), "--resume"], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "no checkpoint" in r.stderr
    out = tmp_path / "run"
    proc = start(out)
    wait_for_bests(out, 1, proc)
    proc.send_signal(signal.SIGINT)
    finish(proc)
    other = [a if a != MAX_SIZE else "6" for a in ARGS]
    r = subprocess.run(CLI + other + ["--out", str(out), "--resume"], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "max_size" in r.stderr, r.stderr


def _children(pid):
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc to find the workers")
def test_a_killed_worker_is_replaced_under_the_cli(tmp_path, whole):
    out = tmp_path / "run"
    proc = start(out)
    wait_for_bests(out, 1, proc)
    kids = _children(proc.pid)
    assert kids, "no worker processes"
    os.kill(kids[0], signal.SIGKILL)
    stdout, stderr = finish(proc)
    assert proc.returncode == 0, stderr
    lines = [x for x in stderr.splitlines() if "died" in x]
    assert len(lines) == 1 and f"pid {kids[0]}" in lines[0] and "replaced" in lines[0], stderr
    assert "worker" in events(out)
    assert outcome(out) == whole
