"""`beyond-grid mcp`: the tool's six methods as an MCP server over stdio
(the official SDK's FastMCP; docs/agent.md section 3).

`python -m agent_tools.mcp_server --session DIR` serves one agent's session
instead (agent_tools.session: the game, seeds, budget and mode are the
session's; every call is logged and counted there, new bests recorded):
check, evaluate, sketch and describe (sketching) or check and evaluate
(coding), without `game` or `seeds` params. This is the server the CLI agent
runners (`beyond-grid agent --agent codex|claude`) configure.

Each MCP tool is one of `agent_tools.tool.Tool`'s methods, with the same
parameters and the same result (as JSON text, and as structured content).
A bad request is an MCP tool error (`isError`) whose text is the JSON-RPC
tool's one-line message. Anything the engine prints goes to stderr, never
into the protocol.
"""
import argparse
import json
import os
import sys

from agent_tools.tool import RpcError, Tool, _clean

SERVER_NAME = "beyond_grid"     # the MCP server's name in an agent's config (tools mcp__beyond_grid__TOOL)

METHODS = ("games", "describe", "check", "evaluate", "sketch", "render")
DOCS = {
    "games": "List the games: {games: [{name, summary}]}.",
    "describe": "A game's description (beyond-grid describe GAME --json): arena, frames, seeds, templates, "
                "sensors, functions, patterns.",
    "check": "Check a policy (DSL program text, or original, original:N, reference, trivial): {ok, size, text}.",
    "evaluate": "Score a policy on the game's evaluation seeds (seeds: a count, the first N, or a list): "
                "{seeds, scores, min, mean, size, text, trace}.",
    "sketch": "Sketch search: fill the sketch's HOLE (HOLE:type, HOLE or SUB; every occurrence gets the same "
              "fragment) with every fragment up to max_size nodes (default 10) and return the best "
              "completed policy per fragment size: {sketch, hole, binder, max_size, best, tested, stopped, "
              "elapsed}.",
    "render": "Draw one rollout to path (.gif, .png or .mp4): {file, seed, score, frames}.",
}


def call_tool(tool, method: str, params: dict):
    """One method call as an MCP result: the JSON result, or an error with the
    tool's one-line message. `tool`: a Tool, or a Session (its call is logged
    and counted)."""
    from mcp.types import CallToolResult, TextContent
    params = {k: v for k, v in params.items() if v is not None}
    try:
        result = _clean(tool.call(method, params))
    except RpcError as err:
        return CallToolResult(content=[TextContent(type="text", text=err.message)], isError=True)
    except Exception as err:   # never a traceback
        line = " ".join(str(err).split())[:500]
        return CallToolResult(content=[TextContent(type="text", text=f"internal error: {type(err).__name__}: "
                                                                     f"{line}")], isError=True)
    return CallToolResult(content=[TextContent(type="text", text=json.dumps(result))],
                          structuredContent=result, isError=False)


def _arguments_problem(method: str, err) -> str:
    """A pydantic ValidationError of a tool's arguments as one line, as the
    JSON-RPC tool words its own ("check: 'policy' is required")."""
    by_name: dict[str, list[str]] = {}
    for e in err.errors():
        loc = e.get("loc") or ("arguments",)
        msgs = by_name.setdefault(str(loc[0]), [])      # a union's alternatives: one name, several messages
        msg = "is required" if e.get("type") == "missing" else " ".join(str(e.get("msg", "is invalid")).split())
        if msg not in msgs:
            msgs.append(msg)
    return f"{method}: " + "; ".join(f"'{name}' is required" if msgs == ["is required"]
                                     else f"'{name}': {' or '.join(msgs)}" for name, msgs in by_name.items())


def _fastmcp(name: str):
    """A FastMCP server whose argument errors are one line (FastMCP's own
    text is pydantic's several-line report)."""
    from mcp.server.fastmcp import FastMCP
    from mcp.server.fastmcp.exceptions import ToolError
    from pydantic import ValidationError

    class Server(FastMCP):
        async def call_tool(self, name, arguments):
            try:
                return await super().call_tool(name, arguments)
            except ToolError as err:
                if isinstance(err.__cause__, ValidationError):
                    raise ToolError(_arguments_problem(name, err.__cause__)) from None
                raise
    return Server(name)


def build_server(tool: Tool | None = None):
    """The FastMCP server with the six tools."""
    from mcp.types import CallToolResult
    tool = Tool() if tool is None else tool
    server = _fastmcp("beyond-grid")

    def games() -> CallToolResult:
        return call_tool(tool, "games", {})

    def describe(game: str) -> CallToolResult:
        return call_tool(tool, "describe", {"game": game})

    def check(game: str, policy: str) -> CallToolResult:
        return call_tool(tool, "check", {"game": game, "policy": policy})

    def evaluate(game: str, policy: str, seeds: int | list[int] | None = None) -> CallToolResult:
        return call_tool(tool, "evaluate", {"game": game, "policy": policy, "seeds": seeds})

    def sketch(game: str, sketch: str, max_size: int | None = None, antipatterns: list[str] | None = None,
               seeds: int | None = None, minutes: float | None = None) -> CallToolResult:
        return call_tool(tool, "sketch", {"game": game, "sketch": sketch, "max_size": max_size,
                                          "antipatterns": antipatterns, "seeds": seeds, "minutes": minutes})

    def render(game: str, policy: str, path: str, seed: int | None = None, every: int | None = None,
               frame: int | None = None) -> CallToolResult:
        return call_tool(tool, "render", {"game": game, "policy": policy, "path": path, "seed": seed,
                                          "every": every, "frame": frame})

    for fn in (games, describe, check, evaluate, sketch, render):
        server.add_tool(fn, name=fn.__name__, description=DOCS[fn.__name__])
    return server


SESSION_DOCS = {
    "check": "Type-check a policy (one DSL expression of type action): {ok, size, text}.",
    "evaluate": "Score a complete policy on the session's seeds: {seeds, scores, min, mean, size, text, trace}. "
                "The objective is `min`. One policy test.",
    "sketch": "Sketch search: fill the sketch's HOLE (HOLE:type, or HOLE typed by its position; every "
              "occurrence gets the same fragment) with every fragment up to max_size nodes (default 10), "
              "antipatterns (DSL, may use #0) excluded; the best completed policy per fragment size. "
              "Every candidate scored is a policy test; minutes caps it (and the session's budget does).",
    "describe": "The game's description as JSON.",
}


def build_session_server(session):
    """The FastMCP server of one session (agent_tools.session.Session): its
    mode's tools, with the game and seeds fixed by the session."""
    from mcp.types import CallToolResult, ToolAnnotations
    server = _fastmcp(SERVER_NAME)

    def check(policy: str) -> CallToolResult:
        return call_tool(session, "check", {"policy": policy})

    def evaluate(policy: str) -> CallToolResult:
        return call_tool(session, "evaluate", {"policy": policy})

    def sketch(sketch: str, max_size: int | None = None, antipatterns: list[str] | None = None,
               minutes: float | None = None) -> CallToolResult:
        return call_tool(session, "sketch", {"sketch": sketch, "max_size": max_size,
                                             "antipatterns": antipatterns, "minutes": minutes})

    def describe() -> CallToolResult:
        return call_tool(session, "describe", {})

    # read-only: nothing outside the session folder changes (Codex runs such tools without asking)
    safe = ToolAnnotations(readOnlyHint=True, destructiveHint=False, openWorldHint=False)
    for fn in (check, evaluate, sketch, describe):
        if fn.__name__ in session.tools:
            server.add_tool(fn, name=fn.__name__, description=SESSION_DOCS[fn.__name__], annotations=safe)
    return server


def serve(session_dir: str | None = None, tool: Tool | None = None) -> int:
    """Serve MCP on the process's stdin/stdout until stdin ends (with
    `session_dir`, that session's tools; else `tool`'s, default a new
    Tool's). File descriptor 1 is pointed at
    stderr while serving, so that only protocol messages reach the real
    stdout."""
    import anyio
    from mcp.server.stdio import stdio_server
    if session_dir is None:
        server = build_server(tool)
    else:
        from agent_tools.session import Session
        session = Session.open(session_dir)
        server = build_session_server(session)
        session.register_server()
    sys.stdout.flush()
    fd = os.dup(1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    out = os.fdopen(fd, "w", encoding="utf-8", buffering=1)

    async def run():
        async with stdio_server(stdout=anyio.wrap_file(out)) as (read, write):
            low = server._mcp_server
            await low.run(read, write, low.create_initialization_options())
    try:
        anyio.run(run)
    except KeyboardInterrupt:
        return 130
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m agent_tools.mcp_server",
                                 description="The tool as an MCP server over stdio.")
    ap.add_argument("--session", default=None, metavar="DIR",
                    help="serve this session's tools (agent_tools.session), logging and counting every call")
    args = ap.parse_args(argv)
    from agent_tools.session import SessionError
    try:
        return serve(args.session)
    except SessionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["METHODS", "SERVER_NAME", "build_server", "build_session_server", "call_tool", "main", "serve"]
