"""The command line: each command works, and bad input is one line on stderr
with exit status 2."""
import json
import subprocess
import sys

import pytest

CLI = [sys.executable, "-m", "beyond_grid_cli"]


def run(*args, timeout=300):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=timeout)


def test_games_lists_one_a_line():
    r = run("games")
    assert r.returncode == 0 and r.stderr == ""
    names = r.stdout.split()
    assert len(names) == 14 and {"Chase", "Pathfinding", "ButtonCheese", "Football"} <= set(names)


def test_describe_gives_sensors_and_rules():
    r = run("describe", "pathfinding")
    assert r.returncode == 0, r.stderr
    assert "- goal: object" in r.stdout and "5 evaluation seeds" in r.stdout
    assert "- s: bool" in r.stdout


def test_describe_json():
    r = run("describe", "mousecats", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["name"] == "MouseCats" and d["arena"] == [9, 9] and d["frames"] == 3600
    assert d["seeds"] == list(range(3, 53)) and d["player"] == "Mouse"
    cats = next(t for t in d["templates"] if t["name"] == "Cat")
    assert cats["count"] == 12 and cats["radius"] == pytest.approx(0.2)
    assert cats["speed"] == pytest.approx(0.8 * 0.04 * 60)
    assert d["sensors"] == {"cat": "object"}
    assert d["functions"] == ["raydist", "turn", "rundist"]
    r = run("describe", "football", "--json")
    d = json.loads(r.stdout)
    assert d["frames"] == 10800 and d["arena"] == [28, 20]
    assert {t["name"]: t["count"] for t in d["templates"]}["PlayerB"] == 5


def test_play_json_is_one_object():
    r = run("play", "chase", "--policy", "(goto goal)", "--seeds", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"scores", "min", "mean"} and len(out["scores"]) == 2
    assert out["min"] == min(out["scores"])


@pytest.mark.slow           # every game's original policies, one process each (~10 s)
def test_play_runs_the_original_programs_unchanged():
    r = run("play", "chase", "--policy", "original", "--seeds", "1", "--json")
    assert r.returncode == 0, r.stderr
    r = run("play", "football", "--policy",
            "(if empty (if (< (distance self home) 3) (goto ball) (goto home)) (if goalAhead use (goto goal)))",
            "--seeds", "1", "--json")
    assert r.returncode == 0, r.stderr


def test_play_reads_program_files(tmp_path):
    f = tmp_path / "p.dsl"
    f.write_text("; chase it\n(goto goal)\n")
    r = run("play", "chase", "--policy", f"@{f}", "--seed-list", "3")
    assert r.returncode == 0 and "seed    3" in r.stdout


def test_play_trace_writes_a_line_per_frame(tmp_path):
    out = tmp_path / "t.jsonl"
    r = run("play", "chase", "--policy", "(goto goal)", "--seed-list", "3", "--trace", str(out))
    assert r.returncode == 0, r.stderr
    lines = [json.loads(s) for s in out.read_text().splitlines()]
    assert len(lines) == 3600 and [x["frame"] for x in lines[:3]] == [1, 2, 3]
    first = lines[0]
    assert set(first) >= {"frame", "objects", "reward", "events"}
    robot = next(o for o in first["objects"] if o["template"] == "Robot")
    assert set(robot) >= {"id", "template", "x", "y", "dir", "alive", "action"}
    assert robot["action"]["move"] in ("forward", "turn", "back", "none")
    assert isinstance(robot["action"]["use"], bool) and len(robot["action"]["vector"]) == 2
    button = next(o for o in first["objects"] if o["template"] == "Button")
    assert "action" in button           # the target runs its own script
    total = sum(x["reward"] for x in lines)
    score = json.loads(run("play", "chase", "--policy", "(goto goal)", "--seed-list", "3",
                           "--json").stdout)["min"]
    assert total == score


@pytest.mark.parametrize("suffix", ["png", "gif"])
def test_render_writes_a_picture(tmp_path, suffix):
    out = tmp_path / f"r.{suffix}"
    r = run("render", "lawnmower", "--policy", "reference", "--seed", "4", "--frame", "120", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000
    from PIL import Image
    img = Image.open(out)
    assert img.size[0] > 200
    if suffix == "gif":
        assert img.n_frames > 10


@pytest.mark.parametrize("args, fragment", [
    (("play", "chsae", "--policy", "(goto goal)"), "unknown game 'chsae' (did you mean 'Chase'?)"),
    (("play", "chase", "--policy", "(goto gaol)"), "unknown name 'gaol' (did you mean 'goal'?)"),
    (("play", "chase", "--policy", "(goto goal"), "program:1:11: unclosed '('"),
    (("play", "chase", "--policy", "(go (distance self goal))"), "vector"),
    (("play", "chase", "--policy", "(seq (reward 1.0) (go dir))"), "reward"),
    (("play", "chase", "--policy", "(go (tile (dir self)))"), "tile"),
    (("play", "chase", "--policy", "@/no/such/file"), "cannot read program file"),
    (("play", "chase", "--policy", "reference", "--seeds", "0"), "--seeds must be at least 1"),
    (("play", "chase", "--policy", "reference", "--seeds", "100"), "has 50 evaluation seeds"),
    (("play", "chase", "--policy", "reference", "--seed-list", ""), "--seed-list is empty"),
    (("play", "chase", "--policy", "reference", "--seed-list", "3,4,3"), "seed 3 is given more than once"),
    # (small budgets and a throwaway --out, so that a regression fails fast instead of searching)
    (("search", "chase", "--seeds", "500", "--max-size", "2", "--minutes", "0.01", "--out", "/tmp/never-made"),
     "--seeds 500: Chase has 50 evaluation"),
    (("sketch", "chase", "(if (< 1 (distance self goal)) HOLE (goto goal))", "--seeds", "500", "--max-size", "2",
      "--minutes", "0.01", "--out", "/tmp/never-made"), "--seeds 500: Chase has 50 evaluation"),
    (("sketch", "chase", "(if (< 1 (distance self goal)) HOLE (goto goal))", "--max-sketches", "3",
      "--max-size", "2", "--minutes", "0.01", "--out", "/tmp/never-made"), "--max-sketches is an --auto option"),
    (("render", "chase", "--policy", "reference", "--frame", "-5", "-o", "x.png"), "--frame must be at least 1"),
    (("search", "chase", "--min-size", "9", "--max-size", "3"), "nothing to search"),
    (("render", "chase", "--policy", "reference", "-o", "x.jpg"), "must end in .gif, .mp4 or .png"),
    (("render", "chase", "--policy", "reference", "-o", "/no/such/dir/x.png"), "cannot write"),
    (("play", "chase", "--policy", "(goto goal)", "--trace", "/no/such/dir/t.jsonl"), "cannot write"),
])
def test_bad_input_is_one_line_and_status_2(args, fragment):
    r = run(*args)
    assert r.returncode == 2, r.stdout
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: "), r.stderr
    assert fragment in r.stderr
    assert r.stdout == ""


def test_broken_spec_file_is_one_line(tmp_path):
    spec = tmp_path / "broken.yaml"
    spec.write_text("name: Broken\narena: [8, 8]\nplayer: Robot\n"
                    "templates:\n  Robot:\n    shape: [cone, 0.5]\n    policy: \"(go dir)\"\n"
                    "setup: [\"(create Robot)\"]\n")
    r = run("play", str(spec), "--policy", "(go dir)")
    assert r.returncode == 2
    assert r.stderr.startswith("error: broken.yaml: templates.Robot.shape")
    assert "cone" in r.stderr and r.stderr.count("\n") == 1


def test_bytes_that_are_not_utf8_are_one_line(tmp_path):
    spec = tmp_path / "b8.yaml"
    spec.write_bytes(b"\x00\xff\xfe")
    r = run("play", str(spec), "--policy", "trivial")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == "error: b8.yaml: not UTF-8 text (byte 0xff at offset 1)\n"
    prog = tmp_path / "p.dsl"
    prog.write_bytes(b"(goto \xff goal)")
    r = run("play", "chase", "--policy", f"@{prog}", "--seed-list", "3")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == f"error: {prog}: not UTF-8 text (byte 0xff at offset 6)\n"
    prog.write_bytes(b"\xef\xbb\xbf(goto \xff goal)")          # the offset is the file's, mark included
    r = run("play", "chase", "--policy", f"@{prog}", "--seed-list", "3")
    assert r.stderr == f"error: {prog}: not UTF-8 text (byte 0xff at offset 9)\n"
    r = subprocess.run([sys.executable, "-m", "dsl", "format", "-"], input=b"(goto \xff goal)",
                       capture_output=True, timeout=60)
    assert r.returncode == 2 and r.stderr == b"error: <stdin>: not UTF-8 text (byte 0xff at offset 6)\n"


def test_a_program_file_may_start_with_a_byte_order_mark(tmp_path):
    prog = tmp_path / "bom.dsl"
    prog.write_bytes(b"\xef\xbb\xbf(goto goal)\n")
    r = run("play", "chase", "--policy", f"@{prog}", "--seed-list", "3")
    assert r.returncode == 0 and "seed    3" in r.stdout, r.stderr


def test_help_on_every_command():
    for cmd in ("games", "describe", "play", "render", "search", "sketch", "tool", "mcp", "agent", "ppo"):
        r = run(cmd, "--help")
        assert r.returncode == 0 and "usage:" in r.stdout
        if cmd in ("tool", "mcp"):      # says what it does, not only its usage line
            assert "stdin" in r.stdout or "stdio" in r.stdout


def test_play_names_the_files_alternatives_by_number():
    r = run("play", "ButtonCats", "--policy", "original:2", "--seeds", "1", "--json")
    assert r.returncode == 0, r.stderr
    r = run("play", "ButtonCats", "--policy", "original:3", "--seeds", "1")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == [
        "error: ButtonCats has no policy original:3; its file keeps original, original:2"]
