"""`beyond-grid mcp` (agent_tools.mcp_server): the tool's methods over MCP
stdio, driven by the SDK's own client."""
from __future__ import annotations

import json
import sys

import pytest

pytest.importorskip("mcp.server.fastmcp")

import anyio  # noqa: E402
from mcp import ClientSession, StdioServerParameters  # noqa: E402
from mcp.client.stdio import stdio_client  # noqa: E402

from agent_tools.mcp_server import METHODS  # noqa: E402
from agent_tools.tool import Tool  # noqa: E402

GAME = "ButtonCheese"
POLICY = "(if (< constant (distance self cheese)) (goto button) (goto cheese))"


def _session_calls():
    async def go():
        params = StdioServerParameters(command=sys.executable, args=["-m", "beyond_grid_cli", "mcp"])
        out = {}
        async with stdio_client(params) as (read, write), ClientSession(read, write) as session:
            with anyio.fail_after(120):
                await session.initialize()
                out["tools"] = await session.list_tools()
                out["check"] = await session.call_tool("check", {"game": GAME, "policy": POLICY})
                out["evaluate"] = await session.call_tool("evaluate", {"game": GAME, "policy": POLICY,
                                                                       "seeds": 2})
                out["bad"] = await session.call_tool("check", {"game": GAME, "policy": "(go goal"})
                out["effect"] = await session.call_tool("check", {"game": GAME, "policy": "(reward 1)"})
                out["nogame"] = await session.call_tool("describe", {"game": "NoSuchGame"})
                out["missing"] = await session.call_tool("check", {"game": GAME})
                out["mistyped"] = await session.call_tool("evaluate", {"game": GAME, "policy": POLICY,
                                                                       "seeds": "x"})
        return out
    return anyio.run(go)


@pytest.fixture(scope="module")
def calls():
    return _session_calls()


def _json(res):
    assert not res.isError, res
    assert len(res.content) == 1 and res.content[0].type == "text"
    return json.loads(res.content[0].text)


def test_lists_the_six_methods(calls):
    tools = {t.name: t for t in calls["tools"].tools}
    assert set(tools) == set(METHODS)
    ev = tools["evaluate"].inputSchema
    assert set(ev["required"]) == {"game", "policy"} and "seeds" in ev["properties"]
    sk = tools["sketch"].inputSchema
    assert set(sk["properties"]) == {"game", "sketch", "max_size", "antipatterns", "seeds", "minutes"}
    assert set(tools["render"].inputSchema["properties"]) == {"game", "policy", "path", "seed", "every", "frame"}


def test_results_are_the_tools(calls):
    tool = Tool()
    assert _json(calls["check"]) == tool.call("check", {"game": GAME, "policy": POLICY})
    got = _json(calls["evaluate"])
    want = tool.call("evaluate", {"game": GAME, "policy": POLICY, "seeds": 2})
    assert got == json.loads(json.dumps(want))
    assert got["seeds"] == list(tool.game(GAME).spec.seeds[:2])
    assert calls["evaluate"].structuredContent == got


def test_errors_are_tool_errors_with_one_line(calls):
    for key, part in (("bad", "policy:"), ("effect", "effect"), ("nogame", "NoSuchGame"),
                      ("missing", "check: 'policy' is required"), ("mistyped", "evaluate: 'seeds")):
        res = calls[key]
        assert res.isError, res
        msg = res.content[0].text
        assert part in msg and "\n" not in msg and "Traceback" not in msg
    # the same message as the JSON-RPC tool's
    tool = Tool()
    line = tool.handle_line(json.dumps({"jsonrpc": "2.0", "id": 1, "method": "check",
                                        "params": {"game": GAME, "policy": "(reward 1)"}}))
    assert calls["effect"].content[0].text == json.loads(line)["error"]["message"]


# --- a session's server (python -m agent_tools.mcp_server --session DIR) ---------------------------------

GOOD = "(if n (go (from button)) (if (< constant (distance self cheese)) (goto button) (goto cheese)))"


def _session_server_calls(folder):
    async def go():
        params = StdioServerParameters(command=sys.executable,
                                       args=["-m", "agent_tools.mcp_server", "--session", str(folder)])
        out = {}
        async with stdio_client(params) as (read, write), ClientSession(read, write) as session:
            with anyio.fail_after(120):
                await session.initialize()
                out["tools"] = await session.list_tools()
                out["evaluate"] = await session.call_tool("evaluate", {"policy": GOOD})
                out["worse"] = await session.call_tool("evaluate", {"policy": POLICY})
                out["sketch"] = await session.call_tool("sketch", {"sketch": "(go HOLE)"})
        return out
    return anyio.run(go)


def test_session_server_fixes_game_and_seeds_logs_counts_and_records_the_best(tmp_path):
    from agent_tools.session import Session
    s = Session.create(tmp_path / "s", GAME, "coding", minutes=5, seeds=2)
    calls = _session_server_calls(tmp_path / "s")
    tools = {t.name: t for t in calls["tools"].tools}
    assert set(tools) == {"check", "evaluate"}
    assert set(tools["evaluate"].inputSchema["properties"]) == {"policy"}
    assert all(t.annotations.readOnlyHint for t in tools.values())
    got = _json(calls["evaluate"])
    want = Tool().call("evaluate", {"game": GAME, "policy": GOOD, "seeds": s.info["seeds"]})
    assert got == json.loads(json.dumps(want))
    worse = _json(calls["worse"])
    assert calls["sketch"].isError            # coding mode: no sketch tool
    info = json.loads((tmp_path / "s" / "session.json").read_text())
    assert info["tests"] == 2 and info["calls"] == 2
    assert info["best"]["policy"] == got["text"] and info["best"]["score"] == got["min"] > worse["min"]
    log = [json.loads(line) for line in (tmp_path / "s" / "log.jsonl").read_text().splitlines()]
    assert [(r["method"], r["params"], r["tests"]) for r in log] == [
        ("evaluate", {"policy": GOOD}, 1), ("evaluate", {"policy": POLICY}, 2)]
    disc = [json.loads(line) for line in (tmp_path / "s" / "discoveries.jsonl").read_text().splitlines()]
    assert len(disc) == 1 and disc[0]["tests"] == 1 and disc[0]["scores"] == got["scores"]
    pids = [json.loads(line)["pid"] for line in (tmp_path / "s" / "servers.jsonl").read_text().splitlines()]
    assert len(pids) == 1 and log[0]["pid"] == pids[0]


def test_session_server_without_a_session_is_one_line(tmp_path):
    import subprocess
    p = subprocess.run([sys.executable, "-m", "agent_tools.mcp_server", "--session", str(tmp_path / "none")],
                       capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "no session here" in lines[0]
