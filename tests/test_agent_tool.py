"""`beyond-grid tool` (agent_tools.tool): JSON-RPC 2.0, one request a line."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from agent_tools.tool import INTERNAL_ERROR, INVALID_PARAMS, INVALID_REQUEST, METHOD_NOT_FOUND, PARSE_ERROR, Tool
from beyond_grid.engine import Game
from beyond_grid.registry import load_game_spec

GAME = "ButtonCheese"
POLICY = "(if (< constant (distance self cheese)) (goto button) (goto cheese))"
ROOT = "(if (< constant (distance self cheese)) HOLE (goto cheese))"


@pytest.fixture(scope="module")
def tool():
    return Tool()


def call(tool, method, params=None, rid=1):
    req = {"jsonrpc": "2.0", "method": method, "id": rid}
    if params is not None:
        req["params"] = params
    line = tool.handle_line(json.dumps(req))
    assert line is not None and "\n" not in line
    out = json.loads(line)
    assert out["jsonrpc"] == "2.0" and out["id"] == rid
    return out


def result(tool, method, params=None):
    out = call(tool, method, params)
    assert "error" not in out, out
    return out["result"]


def error(tool, method, params=None, code=INVALID_PARAMS):
    out = call(tool, method, params)
    assert out["error"]["code"] == code, out
    msg = out["error"]["message"]
    assert msg and "\n" not in msg and "Traceback" not in msg
    return msg


def test_games_and_describe(tool):
    names = [g["name"] for g in result(tool, "games")["games"]]
    assert GAME in names and "Chase" in names
    d = result(tool, "describe", {"game": "buttoncheese"})
    assert d["name"] == GAME and d["player"]


def test_check(tool):
    r = result(tool, "check", {"game": GAME, "policy": POLICY})
    assert r == {"ok": True, "size": 10, "text": POLICY}
    assert result(tool, "check", {"game": GAME, "policy": "original"})["ok"]
    assert "must be a vector" in error(tool, "check", {"game": GAME, "policy": "(go cheese)"})
    assert "effect" in error(tool, "check", {"game": GAME, "policy": "(reward 1)"})
    assert "hole" in error(tool, "check", {"game": GAME, "policy": ROOT.replace("HOLE", "HOLE:action")})
    assert "unknown game" in error(tool, "check", {"game": "Nope", "policy": POLICY})


def test_evaluate_matches_the_game(tool):
    r = result(tool, "evaluate", {"game": GAME, "policy": POLICY, "seeds": 2})
    game = Game(load_game_spec(GAME))
    seeds = game.spec.first_seeds(2)
    assert r["seeds"] == seeds
    assert r["scores"] == [game.play(POLICY, s) for s in seeds]
    assert r["min"] == min(r["scores"]) and r["size"] == 10
    worst = r["trace"]["worst"]
    assert worst["seed"] in seeds and worst["score"] == r["min"]
    assert worst["reason"] in ("frame limit", "no player left") and worst["frame"] > 0
    assert isinstance(r["trace"]["events"], dict)
    r2 = result(tool, "evaluate", {"game": GAME, "policy": POLICY, "seeds": [seeds[1]]})
    assert r2["scores"] == r["scores"][1:]
    assert "seeds" in error(tool, "evaluate", {"game": GAME, "policy": POLICY, "seeds": 0})
    assert "seeds" in error(tool, "evaluate", {"game": GAME, "policy": POLICY, "seeds": "all"})


def test_sketch(tool):
    r = result(tool, "sketch", {"game": GAME, "sketch": ROOT, "max_size": 3, "seeds": 2,
                                "antipatterns": ["(go (left (to button)))"]})
    assert r["hole"] == "action" and r["tested"] == 2
    assert [b["size"] for b in r["best"]] == [2, 3]
    for b in r["best"]:
        assert set(b) >= {"size", "fragment", "policy", "score", "scores"}
        assert b["policy"] == ROOT.replace("HOLE", b["fragment"])
    assert "hole" in error(tool, "sketch", {"game": GAME, "sketch": POLICY, "max_size": 3})
    assert "max_size" in error(tool, "sketch", {"game": GAME, "sketch": ROOT, "max_size": 0})
    assert "antipatterns" in error(tool, "sketch", {"game": GAME, "sketch": ROOT, "antipatterns": "x"})
    assert "'seeds' 99: ButtonCheese has 50 evaluation seeds" in error(
        tool, "sketch", {"game": GAME, "sketch": ROOT, "max_size": 2, "seeds": 99})


def test_seed_counts_beyond_the_game_and_repeated_seeds_are_refused(tool):
    assert "'seeds' 100: ButtonCheese has 50 evaluation seeds" in error(
        tool, "evaluate", {"game": GAME, "policy": POLICY, "seeds": 100})
    assert "seed 3 is given more than once" in error(tool, "evaluate", {"game": GAME, "policy": POLICY,
                                                                        "seeds": [3, 4, 3]})


def test_render(tool, tmp_path):
    path = tmp_path / "r.png"
    r = result(tool, "render", {"game": GAME, "policy": POLICY, "seed": 3, "path": str(path), "frame": 5})
    assert path.exists() and r["seed"] == 3
    assert error(tool, "render", {"game": GAME, "policy": POLICY, "seed": 3, "path": str(tmp_path / "r.txt")})
    assert "no directory" in error(tool, "render", {"game": GAME, "policy": POLICY,
                                                    "path": str(tmp_path / "no" / "r.png")})
    assert "every must be at least 1" in error(tool, "render", {"game": GAME, "policy": POLICY,
                                                                "path": str(path), "every": 0})
    assert "frame must be at least 1" in error(tool, "render", {"game": GAME, "policy": POLICY,
                                                                "path": str(path), "frame": 0})


def test_error_codes(tool):
    out = json.loads(tool.handle_line("{not json"))
    assert out["error"]["code"] == PARSE_ERROR and out["id"] is None
    for bad in ('{"jsonrpc": "2.0", "id": 7}', '{"jsonrpc": "1.0", "id": 7, "method": "games"}',
                '{"jsonrpc": "2.0", "id": 7, "method": "games", "params": 3}', '[1]', '[]', '"x"'):
        got = json.loads(tool.handle_line(bad))
        got = got[0] if isinstance(got, list) else got
        assert got["error"]["code"] == INVALID_REQUEST, bad
    assert json.loads(tool.handle_line('{"jsonrpc": "2.0", "id": [1], "method": "games"}'))["id"] is None
    error(tool, "nope", code=METHOD_NOT_FOUND)
    error(tool, "__init__", code=METHOD_NOT_FOUND)
    assert "missing param 'game'" in error(tool, "describe", {})
    assert "unknown param" in error(tool, "describe", {"game": GAME, "x": 1})
    assert "must be a string" in error(tool, "describe", {"game": 3})
    assert "params must be an object" in error(tool, "describe", [GAME])
    assert INTERNAL_ERROR == -32603


def test_notifications_and_batches(tool):
    assert tool.handle_line('{"jsonrpc": "2.0", "method": "games"}') is None
    assert tool.handle_line('{"jsonrpc": "2.0", "method": "nope"}') is None
    assert tool.handle_line("   ") is None
    got = json.loads(tool.handle_line(json.dumps([
        {"jsonrpc": "2.0", "method": "check", "params": {"game": GAME, "policy": POLICY}, "id": "a"},
        {"jsonrpc": "2.0", "method": "games"},
        {"jsonrpc": "2.0", "method": "nope", "id": "b"}])))
    assert [g["id"] for g in got] == ["a", "b"] and got[1]["error"]["code"] == METHOD_NOT_FOUND


def test_subprocess_stdin_stdout():
    lines = [
        "this is not json",
        json.dumps({"jsonrpc": "2.0", "method": "check", "params": {"game": GAME, "policy": POLICY}, "id": 1}),
        json.dumps({"jsonrpc": "2.0", "method": "games"}),                  # a notification: no answer
        json.dumps({"jsonrpc": "2.0", "method": "check", "params": {"game": GAME, "policy": "(go"}, "id": 2}),
        json.dumps({"jsonrpc": "2.0", "method": "evaluate",
                    "params": {"game": GAME, "policy": POLICY, "seeds": 1}, "id": 3}),
    ]
    p = subprocess.run([sys.executable, "-m", "beyond_grid_cli", "tool"], input="\n".join(lines) + "\n",
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr
    out = [json.loads(line) for line in p.stdout.splitlines()]
    assert [o["id"] for o in out] == [None, 1, 2, 3]
    assert out[0]["error"]["code"] == PARSE_ERROR
    assert out[1]["result"]["ok"] is True
    assert out[2]["error"]["code"] == INVALID_PARAMS
    assert len(out[3]["result"]["scores"]) == 1


# --- sessions and the tool-call table (agent_tools.session, agent_tools.accounting) -----------------------

def test_session_refuses_after_the_budget_and_logs_it(tmp_path):
    import time

    from agent_tools.accounting import tool_call_table
    from agent_tools.session import Session
    from agent_tools.tool import RpcError
    s = Session.create(tmp_path / "s", GAME, "sketching", minutes=1, seeds=2)
    got = s.call("evaluate", {"policy": POLICY})
    assert got["seeds"] == s.info["seeds"] and s.read()["tests"] == 1
    with pytest.raises(RpcError, match="this session is on ButtonCheese"):
        s.call("evaluate", {"game": "Chase", "policy": POLICY})
    with pytest.raises(RpcError, match="unknown tool 'render'"):
        s.call("render", {"policy": POLICY})
    s.info["minutes"] = 0.5 / 60            # as if half a second had been the budget
    time.sleep(0.6)
    with pytest.raises(RpcError, match=r"Time \(0.00833333 minutes\) is up; nothing was run"):
        s.call("evaluate", {"policy": "(goto cheese)"})
    log = [json.loads(line) for line in (tmp_path / "s" / "log.jsonl").read_text().splitlines()]
    assert [r["ok"] for r in log] == [True, False, False, False] and log[-1]["tests"] == 1
    t = tool_call_table(tmp_path / "s")
    assert (t["calls"], t["direct_evals"], t["refused"], t["errors"], t["tests"]) == (4, 1, 1, 2, 1)
    assert t["best"]["policy"] == got["text"] and t["game"] == GAME and t["mode"] == "sketching"


def _write_log(folder, calls, runner=False):
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "log.jsonl", "w") as fh:
        if runner:
            fh.write(json.dumps({"kind": "start", "game": GAME}) + "\n")
        for k, (method, params, ok, sketch) in enumerate(calls):
            rec = {"t": k, "method": method, "ok": ok, "tests": k,
                   "result": {"sketch": sketch} if ok and method == "sketch" else None}
            rec.update({"kind": "call", "args": params} if runner else {"params": params})
            fh.write(json.dumps(rec) + "\n")
            if runner:
                fh.write(json.dumps({"kind": "reply", "turn": k}) + "\n")


CALLS = [("sketch", {"sketch": "(if HOLE (goto a) (goto b))", "max_size": 4}, True, "(if HOLE:bool (goto a) (goto b))"),
         ("sketch", {"sketch": "(if HOLE (goto a) (goto b))", "max_size": 6}, True, "(if HOLE:bool (goto a) (goto b))"),
         ("sketch", {"sketch": "(go HOLE)"}, True, "(go HOLE:vector)"),
         ("sketch", {"sketch": "(if HOLE:bool (goto a) (goto b))", "max_size": 8}, True,
          "(if HOLE:bool (goto a) (goto b))"),
         ("sketch", {"sketch": "(go HOLE)", "max_size": 3}, True, "(go HOLE:vector)"),     # smaller: no increase
         ("sketch", {"sketch": "(go HOLE"}, False, None),
         ("evaluate", {"policy": "(goto a)"}, True, None), ("evaluate", {"policy": "(goto b)"}, True, None),
         ("evaluate", {"policy": "(goto"}, False, None), ("check", {"policy": "(goto a)"}, True, None)]


@pytest.mark.parametrize("runner", [False, True])
def test_tool_call_table_counts_as_the_paper(tmp_path, runner):
    from agent_tools.accounting import tool_call_table
    _write_log(tmp_path / "run", CALLS, runner)
    t = tool_call_table(tmp_path / "run")
    assert (t["search_attempts"], t["valid_searches"], t["direct_evals"], t["distinct_sketches"]) == (6, 5, 2, 2)
    assert (t["bound_increases"], t["bound_increases_immediate"]) == (2, 1)
    assert (t["calls"], t["checks"], t["errors"], t["tests"]) == (10, 1, 2, 9)


def test_accounting_command_and_agent_report(tmp_path, capsys):
    from agent_tools.accounting import main as accounting_main
    from beyond_grid_cli.main import main
    _write_log(tmp_path / "a" / "session", CALLS)
    _write_log(tmp_path / "b", CALLS[:3])
    assert accounting_main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    text = capsys.readouterr().out
    rows = {line.split("  ")[0]: line.split() for line in text.splitlines()[1:]}
    assert rows["Search attempts"][-3:] == ["6", "3", "9"] and rows["Distinct sketches"][-3:] == ["2", "2", "4"]
    assert rows["Bound increases (imm.)"][-6:] == ["2", "(1)", "1", "(1)", "3", "(2)"]
    assert main(["agent", "--report", str(tmp_path / "b")]) == 0
    assert "Valid searches" in capsys.readouterr().out
    assert main(["agent", "--report", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no log.jsonl" in err[0]


def test_json_rpc_tool_on_a_session(tmp_path):
    from agent_tools.session import Session
    Session.create(tmp_path / "s", GAME, "coding", minutes=5, seeds=2)
    reqs = [{"jsonrpc": "2.0", "id": 1, "method": "evaluate", "params": {"policy": POLICY}},
            {"jsonrpc": "2.0", "id": 2, "method": "sketch", "params": {"sketch": ROOT}},
            {"jsonrpc": "2.0", "id": 3, "method": "evaluate", "params": {"policy": POLICY, "seeds": 3}}]
    p = subprocess.run([sys.executable, "-m", "agent_tools.tool", "--session", str(tmp_path / "s")],
                       input="".join(json.dumps(r) + "\n" for r in reqs), capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    outs = [json.loads(line) for line in p.stdout.splitlines()]
    assert len(outs) == 3 and outs[0]["result"]["seeds"] == list(Game(load_game_spec(GAME)).spec.seeds[:2])
    assert "unknown tool 'sketch'" in outs[1]["error"]["message"]
    assert "fixes the seeds" in outs[2]["error"]["message"]
    info = json.loads((tmp_path / "s" / "session.json").read_text())
    assert info["calls"] == 3 and info["tests"] == 1 and info["best"]["score"] == outs[0]["result"]["min"]
