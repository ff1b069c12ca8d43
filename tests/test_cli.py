"""The command line: each command works, and bad input is one line on stderr
with exit status 2."""
import json
import subprocess
import sys

import pytest

CLI = [sys.executable, "-m", "beyond_grid"]


def run(*args, timeout=300):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=timeout)


def test_games_lists_one_a_line():
    r = run("games")
    assert r.returncode == 0 and r.stderr == ""
    names = r.stdout.split()
    assert {"Chase", "Pathfinding", "ButtonCheese"} <= set(names)


def test_describe_gives_sensors_and_rules():
    r = run("describe", "pathfinding")
    assert r.returncode == 0
    assert "- goal: object" in r.stdout and "5 evaluation seeds" in r.stdout and "respawn b" in r.stdout


def test_play_json_is_one_object():
    r = run("play", "chase", "--policy", "(goto target)", "--seeds", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"scores", "min", "mean"} and len(out["scores"]) == 2
    assert out["min"] == min(out["scores"])


def test_play_reads_program_files(tmp_path):
    f = tmp_path / "p.dsl"
    f.write_text("; chase it\n(goto target)\n")
    r = run("play", "chase", "--policy", f"@{f}", "--seed-list", "3")
    assert r.returncode == 0 and "seed    3" in r.stdout


@pytest.mark.parametrize("suffix", ["png", "gif"])
def test_render_writes_a_picture(tmp_path, suffix):
    out = tmp_path / f"r.{suffix}"
    r = run("render", "chase", "--policy", "reference", "--seed", "2", "--frame", "120", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000
    from PIL import Image
    img = Image.open(out)
    assert img.size[0] > 200
    if suffix == "gif":
        assert img.n_frames > 10


@pytest.mark.parametrize("args, fragment", [
    (("play", "chsae", "--policy", "(goto target)"), "unknown game 'chsae' (did you mean 'Chase'?)"),
    (("play", "chase", "--policy", "(goto tagret)"), "unknown name 'tagret' (did you mean 'target'?)"),
    (("play", "chase", "--policy", "(goto target"), "program:1:13: unclosed '('"),
    (("play", "chase", "--policy", "(go (distance self target))"), "must be vector, got float"),
    (("play", "chase", "--policy", "@/no/such/file"), "cannot read program file"),
    (("play", "chase", "--policy", "reference", "--seeds", "0"), "--seeds must be at least 1"),
    (("render", "chase", "--policy", "reference", "-o", "x.jpg"), "must end in .gif, .mp4 or .png"),
    (("render", "chase", "--policy", "reference", "-o", "/no/such/dir/x.png"), "cannot write"),
])
def test_bad_input_is_one_line_and_status_2(args, fragment):
    r = run(*args)
    assert r.returncode == 2, r.stdout
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: "), r.stderr
    assert fragment in r.stderr
    assert r.stdout == ""


def test_broken_spec_file_is_one_line(tmp_path):
    spec = tmp_path / "broken.yaml"
    spec.write_text("name: Broken\narena: {size: [10, 10]}\nobjects:\n  - name: x\n    shape: cone\n")
    r = run("play", str(spec), "--policy", "use")
    assert r.returncode == 2
    assert r.stderr.strip() == ("error: broken.yaml: objects[0].shape: unknown shape 'cone' "
                                "(sphere, cylinder, capsule, cuboid)")


def test_help_on_every_command():
    for cmd in ("games", "describe", "play", "render"):
        r = run(cmd, "--help")
        assert r.returncode == 0 and "usage:" in r.stdout
