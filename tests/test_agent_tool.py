"""`beyond-grid tool` (agent_tools.tool): JSON-RPC 2.0, one request a line."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from agent_tools.tool import (INTERNAL_ERROR, INVALID_PARAMS, INVALID_REQUEST, METHOD_NOT_FOUND,
                              PARSE_ERROR, Tool)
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
    seeds = game.spec.eval_seeds[:2]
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
