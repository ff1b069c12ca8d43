"""`beyond-grid agent GAME --agent codex|claude`: a CLI coding agent (OpenAI
Codex CLI, Claude Code) on a game, as the paper ran Codex (docs/agent.md
section 7).

1. OUT/workspace/ is the agent's folder: RULES.md (`beyond-grid describe`),
   GRAMMAR.md (the game's constructs, sensors and names), DSL.md (the
   language reference, docs/dsl.md), PROMPT.md (the prompt it is given),
   REPORT.md (its notes). The CLI agents' own sandboxes let them run shell
   commands in that folder; a policy scored that way (not through the
   tools) is neither counted nor kept;
2. OUT/session/ is a tool session (agent_tools.session) whose clock starts
   when the session is made, just before the workspace is written and the
   agent started; the agent reaches it through a per-run MCP server,
   `python -m agent_tools.mcp_server --session OUT/session`, configured on
   the command line only (the user's own config is not touched):
   * Codex: `codex exec --json --skip-git-repo-check --cd OUT/workspace
     -c mcp_servers.beyond_grid.command="PYTHON" -c mcp_servers.beyond_grid.args=[...]
     -c mcp_servers.beyond_grid.default_tools_approval_mode="approve" ... PROMPT`
   * Claude Code: `claude -p PROMPT --mcp-config OUT/mcp.json --strict-mcp-config
     --allowedTools mcp__beyond_grid__check,... --output-format stream-json --verbose`
     (in OUT/workspace);
3. its stdout is the transcript (OUT/transcript.jsonl: Codex's `--json`
   events, Claude's stream-json), its stderr OUT/agent.stderr;
4. at the budget the agent's process group is ended (SIGTERM, then SIGKILL),
   and so are the session's MCP servers still running (servers.jsonl: an MCP
   client may start its server in a process group of its own); the session
   refuses calls after the budget anyway;
5. the result is the best policy the session recorded (session.json,
   discoveries.jsonl), never what the agent says: OUT/summary.json (with the
   tool-call table, agent_tools.accounting) and OUT/best.dsl.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from agent_tools.accounting import tool_call_table
from agent_tools.runner import AgentError
from agent_tools.session import DISCOVERIES_FILE, Session, SessionError, canonical_mode, read_jsonl

AGENTS = ("codex", "claude")
INSTALL = {"codex": "npm install -g @openai/codex", "claude": "npm install -g @anthropic-ai/claude-code"}
CLAUDE_READ_TOOLS = ("Read", "Glob", "Grep", "Edit(REPORT.md)")
POLL_S = 0.25


def server_command(session_dir: str | Path) -> tuple[str, list[str]]:
    """The per-run MCP server: (command, args)."""
    return sys.executable, ["-m", "agent_tools.mcp_server", "--session", str(Path(session_dir).resolve())]


def mcp_tool_names(server: str, tools) -> list[str]:
    """The tools as an agent names them: mcp__SERVER__TOOL."""
    return [f"mcp__{server}__{t}" for t in tools]


def codex_argv(exe: str, workspace: str | Path, prompt: str, command: str, args: list[str], server: str,
               timeout_s: int, model: str | None = None, extra=()) -> list[str]:
    """`codex exec` with the MCP server given as `-c` overrides."""
    key = f"mcp_servers.{server}"
    argv = [exe, "exec", "--json", "--skip-git-repo-check", "--cd", str(workspace),
            "--sandbox", "workspace-write",
            "-c", f"{key}.command={json.dumps(command)}",
            "-c", f"{key}.args={json.dumps(args)}",
            "-c", f'{key}.default_tools_approval_mode="approve"',
            "-c", f"{key}.startup_timeout_sec=120",
            "-c", f"{key}.tool_timeout_sec={timeout_s}"]
    if model:
        argv += ["--model", model]
    return argv + list(extra) + [prompt]


def claude_argv(exe: str, prompt: str, mcp_config: str | Path, server: str, tools, model: str | None = None,
                extra=()) -> list[str]:
    """`claude -p` with a per-run MCP config and only the session's tools (and reading) allowed."""
    allowed = mcp_tool_names(server, tools) + list(CLAUDE_READ_TOOLS)
    argv = [exe, "-p", prompt, "--mcp-config", str(mcp_config), "--strict-mcp-config",
            "--allowedTools", ",".join(allowed), "--output-format", "stream-json", "--verbose"]
    if model:
        argv += ["--model", model]
    return argv + list(extra)


def dsl_reference() -> str:
    """docs/dsl.md of this checkout (the language reference)."""
    path = Path(__file__).resolve().parents[1] / "docs" / "dsl.md"
    try:
        return path.read_text(encoding="utf-8")
    except OSError:
        raise AgentError(f"{path}: the DSL reference is missing (a source checkout has it)") from None


def prepare_workspace(folder: str | Path, spec, mode: str, seeds: list[int], minutes: float,
                      server: str) -> list[str]:
    """Write the agent's folder; returns the files written."""
    from agent_tools.prompts import grammar_text, workspace_prompt
    from beyond_grid.describe import describe
    folder = Path(folder)
    files = {
        "RULES.md": describe(spec).strip() + "\n",
        "GRAMMAR.md": f"# {spec.name}: what a policy may use\n\n" + grammar_text(spec) + "\n",
        "DSL.md": dsl_reference(),
        "PROMPT.md": workspace_prompt(spec, mode, seeds, minutes, server),
        "REPORT.md": f"# {spec.name}: report\n\n",
    }
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            (folder / name).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise AgentError(f"{folder}: cannot write: {exc.strerror or exc}") from None
    return [str(folder / n) for n in files]


def _kill_group(proc: subprocess.Popen, grace: float) -> None:
    """End the process group (the agent and whatever it started): SIGTERM,
    then after `grace` seconds SIGKILL."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        proc.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            return fh.read().rsplit(")", 1)[-1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def end_servers(session: Session, grace: float) -> list[int]:
    """End the session's MCP servers still running (SIGTERM, then SIGKILL
    after `grace` seconds): only processes whose command line is this
    session's server. Returns the pids ended."""
    mine = []
    for pid in session.servers():
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                cmd = fh.read().split(b"\0")
        except OSError:
            continue
        if b"agent_tools.mcp_server" in cmd and str(session.dir.resolve()).encode() in cmd and _alive(pid):
            try:
                os.kill(pid, signal.SIGTERM)
                mine.append(pid)
            except (ProcessLookupError, PermissionError):
                pass
    end = time.time() + grace
    while any(_alive(p) for p in mine) and time.time() < end:
        time.sleep(0.05)
    for pid in mine:
        if _alive(pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
    return mine


@dataclass
class CliAgentRun:
    """One CLI agent run on one game (see the module doc)."""
    game: str
    mode: str
    agent: str
    out: str
    minutes: float = 20.0
    seeds: int | None = None
    model: str | None = None
    executable: str | None = None       # default: the agent's name on PATH
    extra: list = field(default_factory=list)   # more arguments for the agent's command line
    quiet: bool = False
    grace: float = 5.0                  # seconds between SIGTERM and SIGKILL at the budget
    server: str = "beyond_grid"

    def __post_init__(self):
        if self.agent not in AGENTS:
            raise AgentError(f"--agent must be one of {', '.join(AGENTS)} or openai, got {self.agent!r}")
        try:
            self.mode = canonical_mode(self.mode)
        except SessionError as exc:
            raise AgentError(str(exc)) from None
        if not self.minutes > 0:
            raise AgentError(f"--minutes must be positive, got {self.minutes:g}")

    def say(self, msg: str) -> None:
        if not self.quiet:
            print(msg, file=sys.stderr, flush=True)

    def run(self) -> dict:
        try:
            return self._run()
        except OSError as exc:      # an unwritable --out, a full disk: one line, no traceback
            raise AgentError(f"{self.out}: {exc.strerror or exc}") from None

    def _run(self) -> dict:
        name = self.executable or self.agent
        exe = shutil.which(name)
        if exe is None:
            raise AgentError(f"{name}: not found on PATH (install it: {INSTALL[self.agent]})")
        out = Path(self.out)
        try:
            session = Session.create(out / "session", self.game, self.mode, self.minutes, self.seeds)
        except SessionError as exc:
            raise AgentError(str(exc)) from None
        spec = session.tool.game(session.game).spec
        seeds = list(session.info["seeds"])
        workspace = out / "workspace"
        prepare_workspace(workspace, spec, self.mode, seeds, self.minutes, self.server)
        prompt = (workspace / "PROMPT.md").read_text(encoding="utf-8")
        command, args = server_command(out / "session")
        env = dict(os.environ)
        if self.agent == "codex":
            argv = codex_argv(exe, workspace.resolve(), prompt, command, args, self.server,
                              int(math.ceil(self.minutes * 60)) + 60, self.model, self.extra)
        else:
            config = out / "mcp.json"
            config.write_text(json.dumps({"mcpServers": {self.server: {
                "type": "stdio", "command": command, "args": args}}}, indent=1) + "\n", encoding="utf-8")
            argv = claude_argv(exe, prompt, config.resolve(), self.server, session.tools, self.model, self.extra)
            env["MCP_TOOL_TIMEOUT"] = str(int((self.minutes * 60 + 60) * 1000))
            env.setdefault("MCP_TIMEOUT", "120000")
        (out / "command.json").write_text(json.dumps({"argv": argv, "cwd": str(workspace.resolve())}, indent=1)
                                          + "\n", encoding="utf-8")
        self.say(f"{self.agent} on {session.game} ({self.mode}, {self.minutes:g} min): {workspace}/, "
                 f"transcript {out}/transcript.jsonl")
        started = float(session.info["started"])
        deadline = started + self.minutes * 60.0
        stopped = "agent exited"
        shown = 0
        with open(out / "transcript.jsonl", "wb") as so, open(out / "agent.stderr", "wb") as se:
            try:
                proc = subprocess.Popen(argv, cwd=workspace, stdin=subprocess.DEVNULL, stdout=so, stderr=se,
                                        env=env, start_new_session=True)
            except OSError as exc:
                raise AgentError(f"{exe}: cannot start: {exc.strerror or exc}") from None
            try:
                while proc.poll() is None:
                    if time.time() >= deadline:
                        stopped = "time"
                        break
                    time.sleep(POLL_S)
                    shown = self._progress(session, shown)
            except KeyboardInterrupt:
                stopped = "interrupted"
            finally:
                _kill_group(proc, self.grace if stopped != "agent exited" else 0.5)
                ended = end_servers(session, self.grace)
        self._progress(session, shown)
        rc = proc.returncode
        info = session.read()
        best = info.get("best") or {}
        table = tool_call_table(out / "session")
        summary = {
            "game": session.game, "mode": self.mode, "agent": self.agent, "model": self.model,
            "seeds": seeds, "minutes": self.minutes, "stopped": stopped, "returncode": rc,
            "elapsed": round(time.time() - started, 3), "tool_calls": info.get("calls", 0),
            "tests": info.get("tests", 0), "best": best.get("policy"), "score": best.get("score"),
            "size": best.get("size"), "scores": best.get("scores"), "found_at": best.get("t"),
            "found_via": best.get("via"), "tests_at_best": best.get("tests"), "table": table,
            "session": str(out / "session"), "workspace": str(workspace),
            "transcript": str(out / "transcript.jsonl"), "servers_ended": ended,
        }
        (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
        if best.get("policy"):
            (out / "best.dsl").write_text(best["policy"] + "\n", encoding="utf-8")
        return summary

    def _progress(self, session: Session, shown: int) -> int:
        found = read_jsonl(session.dir / DISCOVERIES_FILE)
        for b in found[shown:]:
            score = b.get("score")
            shown_score = "-" if score is None else format(score, "g")
            self.say(f"[{b.get('t', 0):6.0f}s] best {shown_score} (size {b.get('size')}, {b.get('via')}, "
                     f"{b.get('tests')} tests): {b.get('policy')}")
        return max(shown, len(found))


def run_cli_agent(args) -> int:
    """`beyond-grid agent --agent codex|claude` from parsed arguments."""
    out = args.out or f"out/agent/{args.game.lower()}-{canonical_mode(args.mode)}-{args.agent}"
    run = CliAgentRun(game=args.game, mode=args.mode, agent=args.agent, out=out, minutes=args.minutes,
                      seeds=args.seeds, model=args.model, executable=args.agent_command,
                      extra=list(args.agent_arg), quiet=args.quiet)
    s = run.run()
    t = s["table"]
    print(f"{s['game']} ({s['mode']}, {s['agent']}): stopped ({s['stopped']}, exit status {s['returncode']}) "
          f"after {s['elapsed']:.1f}s; {s['tool_calls']} tool calls, {s['tests']} policy tests; "
          f"{t['valid_searches']}/{t['search_attempts']} searches, {t['distinct_sketches']} distinct sketches, "
          f"{t['direct_evals']} direct evals")
    if s["best"] is None:
        print("no policy was scored")
    else:
        print(f"best (size {s['size']}, min {s['score']:g} over {len(s['seeds'])} seeds): {s['best']}")
    print(f"wrote {out}/summary.json, {out}/transcript.jsonl, {out}/session/"
          + (f", {out}/best.dsl" if s["best"] else ""))
    return 0


__all__ = ["AGENTS", "AgentError", "CliAgentRun", "claude_argv", "codex_argv", "mcp_tool_names",
           "prepare_workspace", "run_cli_agent", "server_command"]
