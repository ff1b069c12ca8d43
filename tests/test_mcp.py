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
        async with stdio_client(params) as (read, write):
            async with ClientSession(read, write) as session:
                with anyio.fail_after(120):
                    await session.initialize()
                    out["tools"] = await session.list_tools()
                    out["check"] = await session.call_tool("check", {"game": GAME, "policy": POLICY})
                    out["evaluate"] = await session.call_tool("evaluate", {"game": GAME, "policy": POLICY,
                                                                           "seeds": 2})
                    out["bad"] = await session.call_tool("check", {"game": GAME, "policy": "(go goal"})
                    out["effect"] = await session.call_tool("check", {"game": GAME, "policy": "(reward 1)"})
                    out["nogame"] = await session.call_tool("describe", {"game": "NoSuchGame"})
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
    assert got["seeds"] == list(tool.game(GAME).spec.eval_seeds[:2])
    assert calls["evaluate"].structuredContent == got


def test_errors_are_tool_errors_with_one_line(calls):
    for key, part in (("bad", "policy:"), ("effect", "effect"), ("nogame", "NoSuchGame")):
        res = calls[key]
        assert res.isError, res
        msg = res.content[0].text
        assert part in msg and "\n" not in msg and "Traceback" not in msg
    # the same message as the JSON-RPC tool's
    tool = Tool()
    line = tool.handle_line(json.dumps({"jsonrpc": "2.0", "id": 1, "method": "check",
                                        "params": {"game": GAME, "policy": "(reward 1)"}}))
    assert calls["effect"].content[0].text == json.loads(line)["error"]["message"]
