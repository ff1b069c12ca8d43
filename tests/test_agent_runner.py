"""`beyond-grid agent` (agent_tools.runner) against a fake OpenAI-compatible
server on 127.0.0.1 with a scripted, bounded conversation."""
from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

pytest.importorskip("openai")

from agent_tools.prompts import system_prompt  # noqa: E402
from agent_tools.runner import MODE_TOOLS  # noqa: E402
from agent_tools.tool import Tool  # noqa: E402
from beyond_grid_cli.main import main  # noqa: E402

GAME = "ButtonCheese"
POLICY = "(if (< constant (distance self cheese)) (goto button) (goto cheese))"
ROOT = "(if (< constant (distance self cheese)) HOLE (goto cheese))"
MAX_REQUESTS = 20


def _call(name, args, i):
    return {"id": f"call_{i}", "type": "function", "function": {"name": name, "arguments": json.dumps(args)}}


def _reply(message, finish):
    return {"id": "chatcmpl-fake", "object": "chat.completion", "created": 0, "model": "fake",
            "choices": [{"index": 0, "finish_reason": finish, "message": {"role": "assistant", **message}}]}


class FakeModel:
    """Serves the scripted replies in order (then a final message); records
    every request body. At most MAX_REQUESTS are answered."""

    def __init__(self, script):
        self.script = list(script)
        self.requests: list[dict] = []
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers.get("Content-Length", 0))) or b"{}")
                fake.requests.append({"path": self.path, "body": body,
                                      "auth": self.headers.get("Authorization")})
                n = len(fake.requests)
                if n > MAX_REQUESTS:
                    self.send_response(500)
                    self.end_headers()
                    return
                step = fake.script[n - 1] if n <= len(fake.script) else {"content": "done"}
                time.sleep(step.get("delay", 0.0))      # a slow model: the reply comes after this
                if "tool_calls" in step:
                    out = _reply({"content": None, "tool_calls": [_call(nm, a, f"{n}_{k}") for k, (nm, a)
                                                                  in enumerate(step["tool_calls"])]},
                                 "tool_calls")
                else:
                    out = _reply({"content": step["content"]}, "stop")
                data = json.dumps(out).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=10)


def _run(tmp_path, script, mode="coding", extra=()):
    out = tmp_path / "agent"
    with FakeModel(script) as fake:
        rc = main(["agent", GAME, "--mode", mode, "--model", "fake-model", "--base-url", fake.url,
                   "--api-key", "dummy", "--seeds", "2", "--out", str(out), "--max-turns", "6", "--quiet",
                   *extra])
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    summary = json.loads((out / "summary.json").read_text())
    return rc, fake, out, log, summary


def test_coding_agent_runs_calls_logs_and_keeps_the_best(tmp_path, capsys):
    script = [{"tool_calls": [("check", {"policy": POLICY})]},
              {"tool_calls": [("evaluate", {"policy": POLICY})]},
              {"content": f"My best policy is {POLICY}"}]
    rc, fake, out, log, summary = _run(tmp_path, script)
    assert rc == 0
    assert len(fake.requests) == 3
    first = fake.requests[0]["body"]
    assert first["model"] == "fake-model" and fake.requests[0]["auth"] == "Bearer dummy"
    assert [t["function"]["name"] for t in first["tools"]] == list(MODE_TOOLS["coding"])
    assert first["messages"][0]["role"] == "system" and "MINIMUM" in first["messages"][0]["content"]
    # the tool results went back to the model, as the tool's results
    tool = Tool()
    seeds = list(tool.game(GAME).spec.seeds[:2])
    want_check = tool.call("check", {"game": GAME, "policy": POLICY})
    want_eval = json.loads(json.dumps(tool.call("evaluate", {"game": GAME, "policy": POLICY, "seeds": seeds})))
    msgs = fake.requests[2]["body"]["messages"]
    tool_msgs = [m for m in msgs if m["role"] == "tool"]
    assert [m["tool_call_id"] for m in tool_msgs] == ["call_1_0", "call_2_0"]
    assert json.loads(tool_msgs[0]["content"]) == want_check
    assert json.loads(tool_msgs[1]["content"]) == want_eval
    # the log: start, replies, both calls, end
    calls = [r for r in log if r["kind"] == "call"]
    assert [c["method"] for c in calls] == ["check", "evaluate"]
    assert all(c["ok"] and "t" in c and "time" in c for c in calls)
    assert calls[0]["args"] == {"policy": POLICY} and calls[1]["result"]["min"] == want_eval["min"]
    assert [c["tests"] for c in calls] == [0, 1]
    assert log[0]["kind"] == "start" and log[-1]["kind"] == "end"
    # best and summary
    assert (out / "best.dsl").read_text().strip() == want_eval["text"]
    assert summary["best"] == want_eval["text"] and summary["score"] == want_eval["min"]
    assert summary["tool_calls"] == 2 and summary["tests"] == 1 and summary["turns"] == 3
    assert summary["stopped"] == "model stopped" and summary["seeds"] == seeds
    assert "best (size" in capsys.readouterr().out


def test_sketch_mode_counts_candidates_and_refuses_what_is_not_offered(tmp_path):
    script = [{"tool_calls": [("sketch", {"sketch": ROOT, "max_size": 3}), ("render", {"policy": POLICY}),
                              ("evaluate", {"policy": "(go goal"})]},
              {"tool_calls": [("describe", {})]},
              {"content": "done"}]
    rc, fake, out, log, summary = _run(tmp_path, script, mode="sketch")
    assert rc == 0 and len(fake.requests) == 3
    names = [t["function"]["name"] for t in fake.requests[0]["body"]["tools"]]
    assert names == list(MODE_TOOLS["sketch"])
    calls = [r for r in log if r["kind"] == "call"]
    assert [c["method"] for c in calls] == ["sketch", "render", "evaluate", "describe"]
    assert [c["ok"] for c in calls] == [True, False, False, True]
    assert "unknown tool 'render'" in calls[1]["error"] and "policy:" in calls[2]["error"]
    tested = calls[0]["result"]["tested"]
    assert tested > 0 and summary["tests"] == tested and summary["tool_calls"] == 4
    assert summary["found_via"] == "sketch" and summary["best"] == (out / "best.dsl").read_text().strip()
    tool_msgs = [m for m in fake.requests[1]["body"]["messages"] if m["role"] == "tool"]
    assert "error" in json.loads(tool_msgs[1]["content"]) and "error" in json.loads(tool_msgs[2]["content"])


def test_max_turns_bounds_the_loop(tmp_path):
    script = [{"tool_calls": [("check", {"policy": POLICY})]}] * 10
    rc, fake, out, log, summary = _run(tmp_path, script, extra=("--max-turns", "2"))
    assert rc == 0 and len(fake.requests) == 2
    assert summary["stopped"] == "max turns" and summary["turns"] == 2 and summary["best"] is None
    assert not (out / "best.dsl").exists()


def test_unreachable_endpoint_fails_fast_with_one_line(tmp_path):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    url = f"http://127.0.0.1:{port}/v1"
    p = subprocess.run([sys.executable, "-m", "beyond_grid_cli", "agent", GAME, "--mode", "coding",
                        "--model", "m", "--base-url", url, "--out", str(tmp_path / "a")],
                       capture_output=True, text=True, timeout=120,
                       env={**__import__("os").environ, "OPENAI_API_KEY": "dummy"})
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: no model endpoint at {url} ("), p.stderr
    assert p.stdout == ""


def test_prompt_has_the_game_grammar_objective_and_budget():
    from beyond_grid.registry import load_game_spec
    spec = load_game_spec(GAME)
    seeds = list(spec.seeds)
    p = system_prompt(spec, "sketch", seeds, 20, 200)
    assert "# ButtonCheese" in p and "(raydist vector)" in p and "(maxDirection float)" in p
    assert "`cheese`: object" in p and "MINIMUM" in p and "20 minutes" in p and "sketch(" in p
    c = system_prompt(spec, "coding", seeds, 20, 200)
    assert "sketch(" not in c and "evaluate(policy)" in c


def test_more_seeds_than_the_game_has_is_one_line(tmp_path, capsys):
    rc = main(["agent", GAME, "--mode", "coding", "--model", "m", "--base-url", "http://127.0.0.1:9/v1",
               "--api-key", "dummy", "--seeds", "500", "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert rc == 2 and err == "error: --seeds 500: ButtonCheese has 50 evaluation seeds\n", err


def test_the_time_budget_ends_the_run(tmp_path):
    # each reply takes 50 ms, well past the 6 ms budget: the call in it must be refused
    script = [{"tool_calls": [("check", {"policy": POLICY})], "delay": 0.05}] * 3
    rc, fake, out, log, summary = _run(tmp_path, script, extra=("--minutes", "0.0001"))
    assert rc == 0 and summary["stopped"] == "time" and summary["tests"] == 0
    assert len(fake.requests) <= 1      # a call made after the budget is refused, not run
    assert all(not r["ok"] and "is up" in r["error"] for r in log if r["kind"] == "call")


# --- CLI agents (agent_tools.cli_agents): fake `codex` / `claude` executables ---------------------------

FAKE_AGENT = r'''#!PYTHON
"""A fake CLI agent: records its command line, finds the MCP server in it
(codex: -c overrides; claude: --mcp-config), speaks MCP to it with the SDK's
client, claims a policy it never scored, and (FAKE_SLEEP) waits to be killed."""
import asyncio, json, os, sys, time

argv = sys.argv
name = os.path.basename(argv[0])
if name == "codex":
    cfg = dict(argv[i + 1].split("=", 1) for i, a in enumerate(argv) if a == "-c")
    server = next(k.split(".")[1] for k in cfg if k.startswith("mcp_servers."))
    command = json.loads(cfg[f"mcp_servers.{server}.command"])
    args = json.loads(cfg[f"mcp_servers.{server}.args"])
else:
    conf = json.load(open(argv[argv.index("--mcp-config") + 1]))["mcpServers"]
    server, entry = next(iter(conf.items()))
    command, args = entry["command"], entry["args"]
out = {"argv": argv, "cwd": os.getcwd(), "files": sorted(os.listdir(".")), "server": server}


async def go():
    from mcp import ClientSession, StdioServerParameters
    from mcp.client.stdio import stdio_client
    async with stdio_client(StdioServerParameters(command=command, args=args)) as (r, w):
        async with ClientSession(r, w) as s:
            await s.initialize()
            out["tools"] = sorted(t.name for t in (await s.list_tools()).tools)
            out["read_only"] = all(t.annotations.readOnlyHint for t in (await s.list_tools()).tools)
            res = await s.call_tool("evaluate", {"policy": os.environ["FAKE_POLICY"]})
            out["evaluate"] = json.loads(res.content[0].text)
            bad = await s.call_tool("evaluate", {"policy": "(go goal"})
            out["bad"] = [bad.isError, bad.content[0].text]
            if "sketch" in out["tools"]:
                res = await s.call_tool("sketch", {"sketch": os.environ["FAKE_SKETCH"], "max_size": 2})
                out["sketch"] = json.loads(res.content[0].text) if not res.isError else res.content[0].text
            print(json.dumps({"type": "result", "result": "My best policy is (goto cheese), score 1000"}),
                  flush=True)
            json.dump(out, open(os.environ["FAKE_AGENT_RECORD"], "w"))
            if os.environ.get("FAKE_SLEEP"):
                time.sleep(float(os.environ["FAKE_SLEEP"]))


asyncio.run(go())
'''


def _fake_bin(tmp_path, monkeypatch, name):
    import os
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    exe = bin_dir / name
    exe.write_text(FAKE_AGENT.replace("PYTHON", sys.executable, 1))
    exe.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setenv("FAKE_AGENT_RECORD", str(tmp_path / "record.json"))
    monkeypatch.setenv("FAKE_POLICY", POLICY)
    monkeypatch.setenv("FAKE_SKETCH", ROOT)
    return exe


def _cli_run(tmp_path, agent, mode, minutes="5", sleep=None, monkeypatch=None):
    _fake_bin(tmp_path, monkeypatch, agent)
    if sleep is not None:
        monkeypatch.setenv("FAKE_SLEEP", str(sleep))
    out = tmp_path / "run"
    rc = main(["agent", GAME, "--agent", agent, "--mode", mode, "--minutes", minutes, "--seeds", "2",
               "--out", str(out), "--quiet"])
    rec_path = tmp_path / "record.json"
    record = json.loads(rec_path.read_text()) if rec_path.exists() else None
    summary = json.loads((out / "summary.json").read_text())
    return rc, out, record, summary


@pytest.mark.parametrize("agent, mode", [("codex", "coding"), ("claude", "sketching")])
def test_cli_agent_command_line_workspace_and_the_tools_record(tmp_path, monkeypatch, agent, mode, capsys):
    pytest.importorskip("mcp")
    rc, out, rec, summary = _cli_run(tmp_path, agent, mode, monkeypatch=monkeypatch)
    assert rc == 0 and rec is not None
    argv = rec["argv"]
    ws = (out / "workspace").resolve()
    # the workspace: the rules, the grammar, the DSL reference, the prompt, the report
    assert rec["cwd"] == str(ws)
    assert {"RULES.md", "GRAMMAR.md", "DSL.md", "PROMPT.md", "REPORT.md"} <= set(rec["files"])
    assert "# ButtonCheese" in (ws / "RULES.md").read_text() and "maxDirection" in (ws / "DSL.md").read_text()
    prompt = (ws / "PROMPT.md").read_text()
    assert "MINIMUM" in prompt and "5 minutes" in prompt and ("sketch(" in prompt) == (mode == "sketching")
    server = "beyond_grid"
    if agent == "codex":
        assert argv[1:4] == ["exec", "--json", "--skip-git-repo-check"] and argv[argv.index("--cd") + 1] == str(ws)
        overrides = [argv[i + 1] for i, a in enumerate(argv) if a == "-c"]
        assert f'mcp_servers.{server}.command={json.dumps(sys.executable)}' in overrides
        args = json.loads(next(o for o in overrides if o.startswith(f"mcp_servers.{server}.args=")).split("=", 1)[1])
        assert args[:3] == ["-m", "agent_tools.mcp_server", "--session"]
        assert args[3] == str((out / "session").resolve())
        assert f'mcp_servers.{server}.default_tools_approval_mode="approve"' in overrides
        assert argv[-1] == prompt
    else:
        assert argv[1:3] == ["-p", prompt] and "--strict-mcp-config" in argv
        assert argv[argv.index("--output-format") + 1] == "stream-json" and "--verbose" in argv
        allowed = argv[argv.index("--allowedTools") + 1].split(",")
        assert {f"mcp__{server}__{t}" for t in ("check", "evaluate", "sketch", "describe")} <= set(allowed)
        conf = json.loads(Path(argv[argv.index("--mcp-config") + 1]).read_text())["mcpServers"][server]
        assert conf["command"] == sys.executable and conf["args"][1] == "agent_tools.mcp_server"
    # the mode's tools, read-only; the game and seeds fixed by the session
    want = ["check", "evaluate"] + (["describe", "sketch"] if mode == "sketching" else [])
    assert rec["tools"] == sorted(want) and rec["read_only"]
    tool = Tool()
    seeds = list(tool.game(GAME).spec.seeds[:2])
    assert rec["evaluate"]["seeds"] == seeds
    assert rec["evaluate"] == json.loads(json.dumps(tool.call("evaluate", {"game": GAME, "policy": POLICY,
                                                                           "seeds": seeds})))
    assert rec["bad"][0] and "policy:" in rec["bad"][1]
    # the transcript is the agent's stdout; the result is the session's record, not the agent's claim
    assert "score 1000" in (out / "transcript.jsonl").read_text()
    log = [json.loads(line) for line in (out / "session" / "log.jsonl").read_text().splitlines()]
    assert [r["method"] for r in log] == ["evaluate", "evaluate"] + (["sketch"] if mode == "sketching" else [])
    assert [r["ok"] for r in log][:2] == [True, False] and all("time" in r and "t" in r for r in log)
    tested = rec["sketch"]["tested"] if mode == "sketching" else 0
    assert summary["tests"] == 1 + tested == log[-1]["tests"]
    best_score = max([rec["evaluate"]["min"]] + [r["score"] for r in (rec.get("sketch") or {}).get("best", [])])
    assert summary["score"] == best_score and summary["best"] != "(goto cheese)"
    assert (out / "best.dsl").read_text().strip() == summary["best"]
    disc = [json.loads(line) for line in (out / "session" / "discoveries.jsonl").read_text().splitlines()]
    assert disc[0]["tests"] == 1 and disc[0]["via"] == "evaluate" and disc[-1]["policy"] == summary["best"]
    t = summary["table"]
    assert t["direct_evals"] == 1 and t["eval_attempts"] == 2
    assert (t["search_attempts"], t["valid_searches"]) == ((1, 1) if mode == "sketching" else (0, 0))
    assert summary["stopped"] == "agent exited" and summary["returncode"] == 0
    assert "best (size" in capsys.readouterr().out


def test_cli_agent_is_stopped_at_the_budget(tmp_path, monkeypatch):
    pytest.importorskip("mcp")
    import time
    t0 = time.monotonic()
    rc, out, rec, summary = _cli_run(tmp_path, "codex", "coding", minutes="0.3", sleep=600,
                                     monkeypatch=monkeypatch)
    took = time.monotonic() - t0
    assert rc == 0 and summary["stopped"] == "time" and 18 <= took < 60
    assert summary["returncode"] != 0
    # The fake records after its MCP calls; on a loaded machine the server's
    # start (importing the SDK and the engine) and the evaluation can outlast
    # the 18 s budget, and then the agent is stopped before it scored anything
    # (this was the test's one flake: no record.json).
    if rec is None:        # (or stopped between its evaluate and the record)
        assert summary["tests"] in (0, 1) and (summary["score"] is None) == (summary["tests"] == 0)
    else:
        assert summary["score"] == rec["evaluate"]["min"]
    # the agent's process group and the MCP server it started are gone
    pids = [json.loads(line)["pid"] for line in (out / "session" / "servers.jsonl").read_text().splitlines()]
    assert pids and summary["servers_ended"] == pids
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[-1].split()[0]
        except OSError:
            continue
        assert state in ("Z", "X")


def test_cli_agent_missing_executable_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    p = subprocess.run([sys.executable, "-m", "beyond_grid_cli", "agent", GAME, "--agent", "claude",
                        "--out", str(tmp_path / "a")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert p.stderr.strip() == "error: claude: not found on PATH (install it: npm install -g @anthropic-ai/claude-code)"
