"""`python -m dsl`: one-line errors, exit status 2, program sources."""
import subprocess
import sys


def run(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "dsl", *args], input=stdin,
                          capture_output=True, text=True)


def test_check_prints_canonical_text():
    r = run("check", "(go\n  (to   goal))", "--sensor", "goal:object")
    assert r.returncode == 0 and r.stdout.strip() == "(go (to goal))"
    assert "size 3" in r.stderr


def test_errors_are_one_line_with_status_2():
    for args in [("check", "(go (to goal)", "--sensor", "goal:object"),
                 ("check", "(goto gaol)", "--sensor", "goal:object"),
                 ("check", "(go (distance self goal))", "--sensor", "goal:object"),
                 ("check", "(goto goal)", "--sensor", "goal:thing"),
                 ("check", "@/nonexistent/policy.dsl"),
                 ("format", "(go (to goal)))")]:
        r = run(*args)
        assert r.returncode == 2, args
        assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1, r.stderr
        assert "Traceback" not in r.stderr


def test_file_and_stdin_sources(tmp_path):
    f = tmp_path / "p.dsl"
    f.write_text("(goto gaol)\n")
    r = run("check", f"@{f}", "--sensor", "goal:object")
    assert r.returncode == 2 and f"{f}:1:7:" in r.stderr
    r = run("format", "-", "--width", "20", stdin="(if (< (distance self goal) 2.5) use (goto goal))")
    assert r.returncode == 0 and len(r.stdout.splitlines()) > 1


def test_check_takes_templates_types_binders_and_effects():
    r = run("check", "(if (Cat #0) (damage self 1.0 #0))", "--template", "Mouse", "--template", "Cat",
            "--binder", "object", "--effects", "--type", "void")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "(if (== Cat (getTemplate #0)) (damage self 1 #0))"
    r = run("check", "(if (Cat #0) (damage self 1.0 #0))", "--template", "Cat", "--binder", "object",
            "--type", "void")
    assert r.returncode == 2 and "'damage' has an effect" in r.stderr
    r = run("check", "(rundist dir Cat)", "--template", "Cat", "--type", "float")
    assert r.returncode == 0 and "size 4" in r.stderr
    r = run("check", '(changeTileTo "E")', "--effects", "--type", "any")
    assert r.returncode == 2 and "needs a game with tiles" in r.stderr
    r = run("check", '(changeTileTo "E")', "--effects", "--tiles", "--type", "any")
    assert r.returncode == 0
    r = run("check", "use", "--type", "colour")
    assert r.returncode == 2 and "unknown type 'colour'" in r.stderr
